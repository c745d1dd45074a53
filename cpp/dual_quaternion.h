// The rigid transform of a blended dual quaternion, written once for one vertex (float) and
// for a vector of lanes (lanes_t<8> or lanes_t<16>), so that the one-pose and the batch DQS
// kernels give the same bits.
#pragma once
#include <algorithm>
#include <cmath>

#include "simd.h"

namespace pyskin {

PYSKIN_INLINE float lane_sqrt(float v) { return std::sqrt(v); }
template <class V>
PYSKIN_INLINE V lane_sqrt(V v) { return sqrt_lanes(v); }
PYSKIN_INLINE float at_least(float v, float m) { return std::max(v, m); }
template <class V>
PYSKIN_INLINE V at_least(V v, float m) { return v < m ? V{} + m : v; }

// b: a blended dual quaternion, q0 (w, x, y, z) then qe (w, x, y, z), not yet normalised. r:
// rows 0..2 of the 3x4 rigid transform of b / |q0| (row i, column c at 4i + c). |q0|^2 is
// kept above 1e-30 so that padding lanes, whose weights are all zero, stay finite; a real
// vertex's |q0| is positive (its pivot's term has a positive weight and every other term was
// flipped to lean its way).
template <class T>
PYSKIN_INLINE void rigid_from_dual_quaternion(const T* b, T* r) {
    const T len2 = b[0] * b[0] + b[1] * b[1] + b[2] * b[2] + b[3] * b[3];
    const T inv = 1.0f / lane_sqrt(at_least(len2, 1e-30f));
    const T w0 = b[0] * inv, x = b[1] * inv, y = b[2] * inv, z = b[3] * inv;
    const T we = b[4] * inv, ex = b[5] * inv, ey = b[6] * inv, ez = b[7] * inv;
    r[0] = 1 - 2 * (y * y + z * z); r[1] = 2 * (x * y - w0 * z); r[2] = 2 * (x * z + w0 * y);
    r[4] = 2 * (x * y + w0 * z); r[5] = 1 - 2 * (x * x + z * z); r[6] = 2 * (y * z - w0 * x);
    r[8] = 2 * (x * z - w0 * y); r[9] = 2 * (y * z + w0 * x); r[10] = 1 - 2 * (x * x + y * y);
    // t = 2 * vec(qe * conj(q0)) = 2 * (w0 * ve - we * v0 + v0 x ve)
    r[3] = 2 * (w0 * ex - we * x + (y * ez - z * ey));
    r[7] = 2 * (w0 * ey - we * y + (z * ex - x * ez));
    r[11] = 2 * (w0 * ez - we * z + (x * ey - y * ex));
}

}  // namespace pyskin
