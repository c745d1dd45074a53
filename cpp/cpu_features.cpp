#include "cpu_features.h"

#include <cstdlib>
#include <cstring>

namespace pyskin {

bool use_avx2_fma() {
    static const bool yes = [] {
        const char* force = std::getenv("PYSKIN_SIMD");
        if (force && std::strcmp(force, "generic") == 0) return false;
#ifdef PYSKIN_HAVE_AVX2_BUILD
        __builtin_cpu_init();
        return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
#else
        return false;
#endif
    }();
    return yes;
}

}  // namespace pyskin
