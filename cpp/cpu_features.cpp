#include "cpu_features.h"

#include <cstdlib>
#include <cstring>

namespace pyskin {
namespace {

const char* forced_build() {
    const char* force = std::getenv("PYSKIN_SIMD");
    return force ? force : "";
}

}  // namespace

bool use_avx2_fma() {
    static const bool yes = [] {
        if (std::strcmp(forced_build(), "generic") == 0) return false;
#ifdef PYSKIN_HAVE_AVX2_BUILD
        __builtin_cpu_init();
        return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
#else
        return false;
#endif
    }();
    return yes;
}

bool use_avx512() {
    static const bool yes = [] {
        if (!use_avx2_fma() || std::strcmp(forced_build(), "avx2") == 0) return false;
#ifdef PYSKIN_HAVE_AVX2_BUILD
        // libgcc's and compiler-rt's checks include the OS saving the AVX-512 registers (XCR0).
        return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
               __builtin_cpu_supports("avx512dq");
#else
        return false;
#endif
    }();
    return yes;
}

std::size_t widest_lanes() { return use_avx512() ? 16 : 8; }

const char* kernel_build() { return use_avx512() ? "avx512" : use_avx2_fma() ? "avx2" : "generic"; }

}  // namespace pyskin
