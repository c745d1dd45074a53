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

// W floats side by side, one vector register in a build whose registers hold W floats (8:
// AVX2, 16: AVX-512). lanes_t<8> is float8_t.
template <std::size_t W>
struct LaneVector {
    typedef float type __attribute__((vector_size(4 * W)));
};
template <std::size_t W>
using lanes_t = typename LaneVector<W>::type;

// Floats in 64-byte aligned memory (a whole AVX-512 register's worth), zeroed when sized: the
// batch kernels read it as lanes_t vectors with aligned loads.
class AlignedFloats {
public:
    static constexpr std::size_t kAlignment = 64;
    AlignedFloats() = default;
    AlignedFloats(const AlignedFloats&) = delete;
    AlignedFloats& operator=(const AlignedFloats&) = delete;
    ~AlignedFloats() { release(); }
    void resize(std::size_t n) {
        release();
        if (n == 0) return;
        p_ = static_cast<float*>(::operator new(n * sizeof(float), std::align_val_t(kAlignment)));
        std::memset(static_cast<void*>(p_), 0, n * sizeof(float));
    }
    float* data() { return p_; }
    const float* data() const { return p_; }
    // The same memory as vectors of W lanes.
    template <std::size_t W>
    const lanes_t<W>* lanes() const {
        return reinterpret_cast<const lanes_t<W>*>(p_);
    }

private:
    void release() {
        if (p_) ::operator delete(p_, std::align_val_t(kAlignment));
        p_ = nullptr;
    }
    float* p_ = nullptr;
};

// Lane-wise square root of a vector of floats, correctly rounded like std::sqrt.
template <class V>
PYSKIN_INLINE V sqrt_lanes(V v) {
    for (std::size_t i = 0; i < sizeof(V) / sizeof(float); ++i) v[i] = std::sqrt(v[i]);
    return v;
}

// n[0..2] (x, y, z of every lane) scaled to unit length; zero where the length is zero.
template <class V>
PYSKIN_INLINE void normalize_lanes(V* n) {
    const V len = sqrt_lanes(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    const V inv = len > 0.0f ? 1.0f / len : V{};
    for (int c = 0; c < 3; ++c) n[c] *= inv;
}

PYSKIN_INLINE float4_t load4(const float* p) {
    float4_t r;
    std::memcpy(&r, p, sizeof r);
    return r;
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

// Hides where p points from the compiler, so that the loads through p use it as their only
// register instead of base + index: Intel cores split a multiply-add whose memory operand is
// indexed into two micro-ops before issue. It pays only where issue is the limit (kernels
// use it where measured: Model1 one pose AVX-512 -4%, batches AVX2 +2-3%; elsewhere it
// measured 1.5-4% slower).
template <class T>
PYSKIN_INLINE void own_register(const T*& p) {
    __asm__("" : "+r"(p));
}

}  // namespace pyskin
