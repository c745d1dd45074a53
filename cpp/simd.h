// Eight floats side by side through the GCC/Clang vector extension, and the few operations on
// them that more than one kernel needs. Two forms of eight floats: one 256-bit register (for
// the AVX2 + FMA builds of the kernels) and a pair of 128-bit ones (SSE2 on any x86-64, NEON on
// arm64), which compilers handle far better than a 256-bit type split up. Header-only and
// always inlined, so each kernel build compiles them with its own instruction set.
#pragma once
#include <cmath>
#include <cstddef>
#include <cstring>
#include <new>

namespace pyskin {

typedef float float4_t __attribute__((vector_size(16)));
typedef float float8_t __attribute__((vector_size(32)));

#define PYSKIN_INLINE __attribute__((always_inline)) inline
#define PYSKIN_LAMBDA_INLINE __attribute__((always_inline))  // so it compiles inside its caller's AVX2 build

// Eight floats in one 256-bit register.
struct Float8OneRegister {
    float8_t v;
    static PYSKIN_INLINE Float8OneRegister zero() { return {float8_t{0, 0, 0, 0, 0, 0, 0, 0}}; }
    static PYSKIN_INLINE Float8OneRegister load(const float* p) {
        Float8OneRegister r;
        std::memcpy(&r.v, p, sizeof r.v);
        return r;
    }
    PYSKIN_INLINE void madd(float s, const Float8OneRegister& x) { v += s * x.v; }
    PYSKIN_INLINE float operator[](int i) const { return v[i]; }
};

// Eight floats in two 128-bit registers.
struct Float8TwoRegisters {
    float4_t lo, hi;
    static PYSKIN_INLINE Float8TwoRegisters zero() { return {float4_t{0, 0, 0, 0}, float4_t{0, 0, 0, 0}}; }
    static PYSKIN_INLINE Float8TwoRegisters load(const float* p) {
        Float8TwoRegisters r;
        std::memcpy(&r.lo, p, sizeof r.lo);
        std::memcpy(&r.hi, p + 4, sizeof r.hi);
        return r;
    }
    PYSKIN_INLINE void madd(float s, const Float8TwoRegisters& x) {
        const float4_t b = {s, s, s, s};
        lo += b * x.lo;
        hi += b * x.hi;
    }
    PYSKIN_INLINE float operator[](int i) const { return i < 4 ? lo[i] : hi[i - 4]; }
};

// A float8_t in 32-byte aligned memory. alignas: outside an AVX build GCC gives 32-byte vector
// types only 16-byte alignment, while the AVX2 kernels load them with aligned instructions.
struct alignas(32) AlignedFloat8 {
    float8_t v;
};

// A fixed-size array of AlignedFloat8 in 32-byte aligned memory, zeroed when sized.
class AlignedFloat8Array {
public:
    AlignedFloat8Array() = default;
    AlignedFloat8Array(const AlignedFloat8Array&) = delete;
    AlignedFloat8Array& operator=(const AlignedFloat8Array&) = delete;
    ~AlignedFloat8Array() { release(); }
    void resize(std::size_t n) {
        release();
        if (n == 0) return;
        p_ = static_cast<AlignedFloat8*>(::operator new(n * sizeof(AlignedFloat8), std::align_val_t(alignof(AlignedFloat8))));
        std::memset(static_cast<void*>(p_), 0, n * sizeof(AlignedFloat8));  // trivial type: zeroed memory is n zeros
    }
    AlignedFloat8& operator[](std::size_t i) { return p_[i]; }
    const AlignedFloat8* data() const { return p_; }

private:
    void release() {
        if (p_) ::operator delete(p_, std::align_val_t(alignof(AlignedFloat8)));
        p_ = nullptr;
    }
    AlignedFloat8* p_ = nullptr;
};

// Lane-wise square root, correctly rounded like std::sqrt.
PYSKIN_INLINE float8_t sqrt8(float8_t v) {
    for (int i = 0; i < 8; ++i) v[i] = std::sqrt(v[i]);
    return v;
}

PYSKIN_INLINE float4_t load4(const float* p) {
    float4_t r;
    std::memcpy(&r, p, sizeof r);
    return r;
}

PYSKIN_INLINE void store8(float* dst, const float8_t& v) { std::memcpy(dst, &v, sizeof v); }

// Three rows of eight floats (x, y, z of eight lanes).
PYSKIN_INLINE void load_xyz(const float* p, float8_t& x, float8_t& y, float8_t& z) {
    std::memcpy(&x, p, sizeof x);
    std::memcpy(&y, p + 8, sizeof y);
    std::memcpy(&z, p + 16, sizeof z);
}

// A 4 x 4 transpose of rows a, b, c, d.
PYSKIN_INLINE void transpose4(float4_t& a, float4_t& b, float4_t& c, float4_t& d) {
    const float4_t t0 = __builtin_shufflevector(a, b, 0, 4, 1, 5), t1 = __builtin_shufflevector(a, b, 2, 6, 3, 7);
    const float4_t t2 = __builtin_shufflevector(c, d, 0, 4, 1, 5), t3 = __builtin_shufflevector(c, d, 2, 6, 3, 7);
    a = __builtin_shufflevector(t0, t2, 0, 1, 4, 5);
    b = __builtin_shufflevector(t0, t2, 2, 3, 6, 7);
    c = __builtin_shufflevector(t1, t3, 0, 1, 4, 5);
    d = __builtin_shufflevector(t1, t3, 2, 3, 6, 7);
}

}  // namespace pyskin
