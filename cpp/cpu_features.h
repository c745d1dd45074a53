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
