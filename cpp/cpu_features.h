// Which build of the SIMD kernels to run, chosen once per process. Every kernel has a portable
// build; on x86-64 with GCC or Clang there is also an AVX2 + FMA build (PYSKIN_HAVE_AVX2_BUILD),
// run when the processor has both. PYSKIN_SIMD=generic forces the portable build, so the
// tests can check it on any machine.
#pragma once

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define PYSKIN_HAVE_AVX2_BUILD 1
#define PYSKIN_TARGET_AVX2 __attribute__((target("avx2,fma")))
#endif

namespace pyskin {

// True when the AVX2 + FMA builds should run (always false without them).
bool use_avx2_fma();

}  // namespace pyskin

// Runs the chosen build of a kernel: NAME_avx2(args...) where that build exists and
// use_avx2_fma(), else NAME_generic(args...). The one place kernels pick their build.
#ifdef PYSKIN_HAVE_AVX2_BUILD
#define PYSKIN_RUN_BUILD(name, ...) \
    (::pyskin::use_avx2_fma() ? name##_avx2(__VA_ARGS__) : name##_generic(__VA_ARGS__))
#else
#define PYSKIN_RUN_BUILD(name, ...) name##_generic(__VA_ARGS__)
#endif
