/* Peak single-precision multiply-add rate of one core: ten independent chains of vfmadd231ps,
 * so the FMA units, not the latency, set the pace. Prints FMA instructions per second.
 * Argument: 256 (8-wide, AVX2 + FMA; the default) or 512 (16-wide, AVX-512; prints 0 and
 * exits 1 where the CPU or the OS lacks it). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + t.tv_nsec * 1e-9;
}

#define CHAINS(R)                                                                                          \
    "vxorps %%" R "0,%%" R "0,%%" R "0\n vxorps %%" R "1,%%" R "1,%%" R "1\n vxorps %%" R "2,%%" R "2,%%" R \
    "2\n vxorps %%" R "3,%%" R "3,%%" R "3\n vxorps %%" R "4,%%" R "4,%%" R "4\n vxorps %%" R "5,%%" R       \
    "5,%%" R "5\n vxorps %%" R "6,%%" R "6,%%" R "6\n vxorps %%" R "7,%%" R "7,%%" R "7\n vxorps %%" R       \
    "8,%%" R "8,%%" R "8\n vxorps %%" R "9,%%" R "9,%%" R "9\n vxorps %%" R "10,%%" R "10,%%" R             \
    "10\n vxorps %%" R "11,%%" R "11,%%" R "11\n"                                                          \
    "mov %0, %%rcx\n"                                                                                      \
    "1:\n"                                                                                                 \
    "vfmadd231ps %%" R "10,%%" R "11,%%" R "0\n vfmadd231ps %%" R "10,%%" R "11,%%" R "1\n"                \
    "vfmadd231ps %%" R "10,%%" R "11,%%" R "2\n vfmadd231ps %%" R "10,%%" R "11,%%" R "3\n"                \
    "vfmadd231ps %%" R "10,%%" R "11,%%" R "4\n vfmadd231ps %%" R "10,%%" R "11,%%" R "5\n"                \
    "vfmadd231ps %%" R "10,%%" R "11,%%" R "6\n vfmadd231ps %%" R "10,%%" R "11,%%" R "7\n"                \
    "vfmadd231ps %%" R "10,%%" R "11,%%" R "8\n vfmadd231ps %%" R "10,%%" R "11,%%" R "9\n"                \
    "dec %%rcx\n jnz 1b\n"

int main(int argc, char** argv) {
    const int wide = argc > 1 && strcmp(argv[1], "512") == 0;
    if (wide) {
        __builtin_cpu_init();
        if (!__builtin_cpu_supports("avx512f")) {
            printf("0\n");
            return 1;
        }
    }
    const long n = 50000000;
    double best = 1e30;
    for (int rep = 0; rep < 3; ++rep) {
        const double t0 = now();
        if (wide)
            __asm__ volatile(CHAINS("zmm") : : "r"(n) : "rcx", "xmm0", "xmm1", "xmm2", "xmm3", "xmm4", "xmm5",
                             "xmm6", "xmm7", "xmm8", "xmm9", "xmm10", "xmm11");
        else
            __asm__ volatile(CHAINS("ymm") : : "r"(n) : "rcx", "xmm0", "xmm1", "xmm2", "xmm3", "xmm4", "xmm5",
                             "xmm6", "xmm7", "xmm8", "xmm9", "xmm10", "xmm11");
        const double dt = now() - t0;
        if (dt < best) best = dt;
    }
    printf("%.6e\n", 10.0 * n / best);
    return 0;
}
