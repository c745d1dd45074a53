// The output side of the batch kernels, which put eight poses in the lanes: a vertex's x, y,
// z in eight poses come out as 3 x 8 floats, and eight vertices at a time are transposed into
// the (pose, vertex, xyz) outputs with 4 x 4 shuffles.
#pragma once
#include <algorithm>
#include <cstddef>

#include "joint_blend.h"
#include "simd.h"

namespace pyskin {

// buf[3 t + c][p] (component c of vertex first + t in pose p) -> out[p][3 (first + t) + c], for
// t < count and the first `lanes` poses.
PYSKIN_INLINE void write_tile(const float (*buf)[kPoseLanes], std::size_t count, std::size_t first,
                              float* const* out, std::size_t lanes) {
    if (count == kPoseLanes) {
        for (std::size_t h = 0; h < kPoseLanes; h += 4)
            for (std::size_t rb = 0; rb < 3 * kPoseLanes; rb += 4) {
                float4_t c[4] = {load4(buf[rb] + h), load4(buf[rb + 1] + h), load4(buf[rb + 2] + h), load4(buf[rb + 3] + h)};
                transpose4(c[0], c[1], c[2], c[3]);
                for (std::size_t i = 0; i < 4 && h + i < lanes; ++i)
                    std::memcpy(out[h + i] + 3 * first + rb, &c[i], sizeof(float4_t));
            }
        return;
    }
    for (std::size_t p = 0; p < lanes; ++p)
        for (std::size_t t = 0; t < count; ++t)
            for (std::size_t c = 0; c < 3; ++c) out[p][3 * (first + t) + c] = buf[3 * t + c][p];
}

// Vertices [v0, v1) of a block of eight poses, eight vertices at a time: vertex(i, p, n) puts
// vertex i's x, y, z in the eight poses into p[3] (and its normal into n[3] with kNormals);
// each group of eight then leaves through write_tile.
template <bool kNormals, class VertexFn>
PYSKIN_INLINE void pose_lane_vertices(std::size_t v0, std::size_t v1, float* const* out, float* const* outN,
                                      std::size_t lanes, VertexFn&& vertex) {
    alignas(32) float bufP[3 * kPoseLanes][kPoseLanes];
    alignas(32) float bufN[3 * kPoseLanes][kPoseLanes];
    for (std::size_t first = v0; first < v1; first += kPoseLanes) {
        const std::size_t count = std::min(kPoseLanes, v1 - first);
        for (std::size_t t = 0; t < count; ++t) {
            float8_t p[3], n[3];
            vertex(first + t, p, n);
            for (int c = 0; c < 3; ++c) store8(bufP[3 * t + c], p[c]);
            if (kNormals)
                for (int c = 0; c < 3; ++c) store8(bufN[3 * t + c], n[c]);
        }
        write_tile(bufP, count, first, out, lanes);
        if (kNormals) write_tile(bufN, count, first, outN, lanes);
    }
}

}  // namespace pyskin
