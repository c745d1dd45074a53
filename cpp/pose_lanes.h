// The output side of the batch kernels, which put W poses in the lanes (8 or 16): a vertex's
// x, y, z in W poses come out as 3 x W floats, and eight vertices at a time are transposed
// into the (pose, vertex, xyz) outputs with 4 x 4 shuffles. Plain stores: non-temporal ones
// (which skip reading each output line before writing it) measured slower here, 8 or 16 rows
// being written side by side in pieces of 16 bytes (README, batch throughput).
#pragma once
#include <algorithm>
#include <cstddef>
#include <cstring>

#include "joint_blend.h"
#include "kernels.h"
#include "simd.h"

namespace pyskin {

// Vertices per group that write_tile transposes at once: 8 x 3 floats, six 4-float stores per pose.
constexpr std::size_t kTileVertices = 8;

// buf[3 t + c][p] (component c of vertex first + t in pose p) -> out[p][3 (first + t) + c], for
// t < count and the first `lanes` poses.
template <std::size_t W>
PYSKIN_INLINE void write_tile(const float (*buf)[W], std::size_t count, std::size_t first, float* const* out,
                              std::size_t lanes) {
    if (count == kTileVertices) {
        for (std::size_t h = 0; h < lanes; h += 4)
            for (std::size_t rb = 0; rb < 3 * kTileVertices; rb += 4) {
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

// Vertices [v0, v1) of a block of W poses, eight vertices at a time: vertex(i, p, n) puts
// vertex i's x, y, z in the W poses into p[3] (and its normal into n[3] with kNormals); each
// group of eight then leaves through write_tile.
template <std::size_t W, bool kNormals, class VertexFn>
PYSKIN_INLINE void pose_lane_vertices(std::size_t v0, std::size_t v1, const LaneOutputs& out, VertexFn&& vertex) {
    typedef lanes_t<W> V;
    constexpr std::size_t T = kTileVertices;
    // The vertex function writes straight into these (GCC otherwise built each result on the
    // stack and copied it over in a loop of 16-byte moves: 8% of the AVX2 kernel's time).
    alignas(64) V bufP[3 * T];
    alignas(64) V bufN[3 * T];
    const auto* rowsP = reinterpret_cast<const float(*)[W]>(bufP);
    const auto* rowsN = reinterpret_cast<const float(*)[W]>(bufN);
    for (std::size_t first = v0; first < v1; first += T) {
        const std::size_t count = std::min(T, v1 - first);
        for (std::size_t t = 0; t < count; ++t) vertex(first + t, bufP + 3 * t, bufN + 3 * t);
        write_tile<W>(rowsP, count, first, out.positions, out.lanes);
        if (kNormals) write_tile<W>(rowsN, count, first, out.normals, out.lanes);
    }
}

}  // namespace pyskin
