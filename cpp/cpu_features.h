// Which build of the SIMD kernels to run, chosen once per process. Every kernel has a portable
// build; on x86-64 with GCC or Clang there is also an AVX2 + FMA build (PYSKIN_HAVE_AVX2_BUILD),
// run when the processor has both, and the batch kernels and the one-pose LBS kernel have an
// AVX-512 build with sixteen lanes in a register, run when the processor (and the OS) have
// AVX-512 F, VL and DQ. PYSKIN_SIMD=generic forces the portable build and PYSKIN_SIMD=avx2 the
// AVX2 one even where AVX-512 is present, so the tests can check every build a machine can run.
#pragma once
#include <cstddef>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define PYSKIN_HAVE_AVX2_BUILD 1
#define PYSKIN_TARGET_AVX2 __attribute__((target("avx2,fma")))
#define PYSKIN_TARGET_AVX512 __attribute__((target("avx512f,avx512vl,avx512dq,avx2,fma")))
#endif

namespace pyskin {

// True when the AVX2 + FMA builds should run (always false without them).
bool use_avx2_fma();
// True when the AVX-512 builds should run (implies use_avx2_fma()).
bool use_avx512();
// Floats side by side in a register of the widest build this process runs: 16 with AVX-512,
// else 8. The width of skin_batch's blocks of poses and of the one-pose LBS joint tiles.
std::size_t widest_lanes();
// The widest build this process runs: "avx512" (batches and one-pose LBS; one-pose DQS runs
// the AVX2 build), "avx2" or "generic".
const char* kernel_build();

}  // namespace pyskin

// Runs the chosen build of a kernel: NAME_avx2(args...) where that build exists and
// use_avx2_fma(), else NAME_generic(args...). PYSKIN_RUN_WIDE_BUILD(wide, NAME, args...) runs
// NAME_avx512(args...) instead when `wide`: data laid out sixteen lanes wide, which only the
// AVX-512 build makes (widest_lanes()). The one place kernels pick their build.
#ifdef PYSKIN_HAVE_AVX2_BUILD
#define PYSKIN_RUN_BUILD(name, ...) \
    (::pyskin::use_avx2_fma() ? name##_avx2(__VA_ARGS__) : name##_generic(__VA_ARGS__))
#define PYSKIN_RUN_WIDE_BUILD(wide, name, ...) \
    ((wide) ? name##_avx512(__VA_ARGS__) : PYSKIN_RUN_BUILD(name, __VA_ARGS__))
#else
#define PYSKIN_RUN_BUILD(name, ...) name##_generic(__VA_ARGS__)
#define PYSKIN_RUN_WIDE_BUILD(wide, name, ...) PYSKIN_RUN_BUILD(name, __VA_ARGS__)
#endif
