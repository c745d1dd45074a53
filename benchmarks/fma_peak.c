/* Peak 8-wide single-precision multiply-add rate of one core (AVX2 + FMA): ten independent
 * chains, so the FMA units, not the latency, set the pace. Prints FMA instructions per second. */
#include <stdio.h>
#include <time.h>

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + t.tv_nsec * 1e-9;
}

int main(void) {
    const long n = 50000000;
    double best = 1e30;
    for (int rep = 0; rep < 3; ++rep) {
        const double t0 = now();
        __asm__ volatile(
            "vxorps %%ymm0,%%ymm0,%%ymm0\n vxorps %%ymm1,%%ymm1,%%ymm1\n vxorps %%ymm2,%%ymm2,%%ymm2\n"
            "vxorps %%ymm3,%%ymm3,%%ymm3\n vxorps %%ymm4,%%ymm4,%%ymm4\n vxorps %%ymm5,%%ymm5,%%ymm5\n"
            "vxorps %%ymm6,%%ymm6,%%ymm6\n vxorps %%ymm7,%%ymm7,%%ymm7\n vxorps %%ymm8,%%ymm8,%%ymm8\n"
            "vxorps %%ymm9,%%ymm9,%%ymm9\n vxorps %%ymm10,%%ymm10,%%ymm10\n vxorps %%ymm11,%%ymm11,%%ymm11\n"
            "mov %0, %%rcx\n"
            "1:\n"
            "vfmadd231ps %%ymm10,%%ymm11,%%ymm0\n vfmadd231ps %%ymm10,%%ymm11,%%ymm1\n"
            "vfmadd231ps %%ymm10,%%ymm11,%%ymm2\n vfmadd231ps %%ymm10,%%ymm11,%%ymm3\n"
            "vfmadd231ps %%ymm10,%%ymm11,%%ymm4\n vfmadd231ps %%ymm10,%%ymm11,%%ymm5\n"
            "vfmadd231ps %%ymm10,%%ymm11,%%ymm6\n vfmadd231ps %%ymm10,%%ymm11,%%ymm7\n"
            "vfmadd231ps %%ymm10,%%ymm11,%%ymm8\n vfmadd231ps %%ymm10,%%ymm11,%%ymm9\n"
            "dec %%rcx\n jnz 1b\n"
            :
            : "r"(n)
            : "rcx", "xmm0", "xmm1", "xmm2", "xmm3", "xmm4", "xmm5", "xmm6", "xmm7", "xmm8", "xmm9", "xmm10",
              "xmm11");
        const double dt = now() - t0;
        if (dt < best) best = dt;
    }
    printf("%.6e\n", 10.0 * n / best);
    return 0;
}
