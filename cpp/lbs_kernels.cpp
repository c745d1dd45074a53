// LBS kernels (kernels.h): p' = A p with A = sum_j w_j M_j, and n' = normalize(cof(A) n)
// with the blended 3x3.
#include <algorithm>
#include <cstdint>
#include <cstring>

#include "cpu_features.h"
#include "kernels.h"
#include "pose_lanes.h"
#include "simd.h"

namespace pyskin {
namespace {

// The eight lanes of a tile (the AVX2 and portable builds): lane l's (x, y, z) to
// out[3 v .. 3 v + 2] for its vertex v (skipped for -1), 12 bytes per lane so that no
// neighbouring vertex is touched.
PYSKIN_INLINE void scatter_eight(float* out, const std::int32_t* lane, const float8_t& x, const float8_t& y,
                                 const float8_t& z) {
    const float4_t zero4{0, 0, 0, 0};
    float4_t r[8] = {__builtin_shufflevector(x, x, 0, 1, 2, 3), __builtin_shufflevector(y, y, 0, 1, 2, 3),
                     __builtin_shufflevector(z, z, 0, 1, 2, 3), zero4,
                     __builtin_shufflevector(x, x, 4, 5, 6, 7), __builtin_shufflevector(y, y, 4, 5, 6, 7),
                     __builtin_shufflevector(z, z, 4, 5, 6, 7), zero4};
    transpose4(r[0], r[1], r[2], r[3]);
    transpose4(r[4], r[5], r[6], r[7]);
    for (std::size_t l = 0; l < 8; ++l) {
        if (lane[l] < 0) continue;
        float* o = out + 3 * static_cast<std::size_t>(lane[l]);
        std::memcpy(o, &r[l], 2 * sizeof(float));
        o[2] = r[l][2];
    }
}

#ifdef PYSKIN_HAVE_AVX2_BUILD
// The sixteen lanes of a tile (the AVX-512 build) the same way: a 4 x 4 transpose per 128-bit
// chunk of the lanes gives each lane's (x, y, z, 0), which a 12-byte masked store puts at its
// vertex. Written as assembly because the templates that call it are compiled for no
// particular CPU (GCC refuses to inline AVX-512 intrinsics into them); only the AVX-512 build
// instantiates it. As fast as the per-block scratch of 16-byte slots, packed into the output
// afterwards, that it replaces, and it lets a tile hold vertices from anywhere.
typedef float Vec3[3];  // what one lane's store writes (the asm's memory operand)
PYSKIN_INLINE void scatter_sixteen(float* out, const std::int32_t* lane, const lanes_t<16>& x, const lanes_t<16>& y,
                                   const lanes_t<16>& z) {
    typedef lanes_t<16> V;
    const V o{};
    const V xy_lo = __builtin_shufflevector(x, y, 0, 16, 1, 17, 4, 20, 5, 21, 8, 24, 9, 25, 12, 28, 13, 29);
    const V xy_hi = __builtin_shufflevector(x, y, 2, 18, 3, 19, 6, 22, 7, 23, 10, 26, 11, 27, 14, 30, 15, 31);
    const V z_lo = __builtin_shufflevector(z, o, 0, 16, 1, 17, 4, 20, 5, 21, 8, 24, 9, 25, 12, 28, 13, 29);
    const V z_hi = __builtin_shufflevector(z, o, 2, 18, 3, 19, 6, 22, 7, 23, 10, 26, 11, 27, 14, 30, 15, 31);
    // Lane 4c + i is 128-bit chunk c of q[i].
    const V q[4] = {__builtin_shufflevector(xy_lo, z_lo, 0, 1, 16, 17, 4, 5, 20, 21, 8, 9, 24, 25, 12, 13, 28, 29),
                    __builtin_shufflevector(xy_lo, z_lo, 2, 3, 18, 19, 6, 7, 22, 23, 10, 11, 26, 27, 14, 15, 30, 31),
                    __builtin_shufflevector(xy_hi, z_hi, 0, 1, 16, 17, 4, 5, 20, 21, 8, 9, 24, 25, 12, 13, 28, 29),
                    __builtin_shufflevector(xy_hi, z_hi, 2, 3, 18, 19, 6, 7, 22, 23, 10, 11, 26, 27, 14, 15, 30, 31)};
    const unsigned short xyz = 7;  // the mask of the three floats a lane writes
    Vec3 spare;                    // where padding lanes (vertex -1) write
#pragma GCC unroll 16
    for (std::size_t l = 0; l < 16; ++l) {
        Vec3* d = lane[l] < 0 ? &spare : reinterpret_cast<Vec3*>(out + 3 * static_cast<std::size_t>(lane[l]));
        const V& r = q[l % 4];
        if (l < 4) {
            const float4_t low = __builtin_shufflevector(r, r, 0, 1, 2, 3);
            __asm__("vmovups %1, %0%{%2%}" : "=m"(*d) : "v"(low), "Yk"(xyz));
            continue;
        }
#ifdef __clang__  // refuses a 512-bit operand outside AVX-512 code: the chunk goes through a register
        const float4_t quad = l < 8    ? __builtin_shufflevector(r, r, 4, 5, 6, 7)
                              : l < 12 ? __builtin_shufflevector(r, r, 8, 9, 10, 11)
                                       : __builtin_shufflevector(r, r, 12, 13, 14, 15);
        __asm__("vmovups %1, %0%{%2%}" : "=m"(*d) : "v"(quad), "Yk"(xyz));
#else  // a masked extract straight to memory (3% faster than through a register)
        __asm__("vextractf32x4 %3, %1, %0%{%2%}" : "=m"(*d) : "v"(r), "Yk"(xyz), "i"(l / 4));
#endif
    }
}
#endif

// A row (a0, a1, a2, a3) of a blended matrix applied to (x, y, z, 1), written so that every
// build contracts it to the same three multiply-adds: a0 x + (a1 y + (a2 z + a3)).
template <class S, class T>
PYSKIN_INLINE T apply_row(const T* a, S x, S y, S z) {
    return ((a[3] + a[2] * z) + a[1] * y) + a[0] * x;
}

// The unit normal cof(A3) n = n.x * (a1 x a2) + n.y * (a2 x a0) + n.z * (a0 x a1), a_k the
// columns of the blended 3x3 in a (row r, column c at 4r + c); zero where it vanishes.
template <class V, class S>
PYSKIN_INLINE void cofactor_normal(const V* a, S nx, S ny, S nz, V* n) {
    auto cross = [](const V* u, const V* v, V* o) PYSKIN_LAMBDA_INLINE {
        o[0] = u[1] * v[2] - v[1] * u[2];
        o[1] = u[2] * v[0] - v[2] * u[0];
        o[2] = u[0] * v[1] - v[0] * u[1];
    };
    const V c0[3] = {a[0], a[4], a[8]}, c1[3] = {a[1], a[5], a[9]}, c2[3] = {a[2], a[6], a[10]};
    V k12[3], k20[3], k01[3];
    cross(c1, c2, k12);
    cross(c2, c0, k20);
    cross(c0, c1, k01);
    for (int r = 0; r < 3; ++r) n[r] = nx * k12[r] + ny * k20[r] + nz * k01[r];
    normalize_lanes(n);
}

// LBS of joint tiles [begin, end), one pose, the tile's vertices in the lanes: per lane
// A = sum over the tile's joints of w_j M_j (12 multiply-adds each, the joint's matrix
// broadcast to all lanes), then p' = A p. Zero weights add exact zeros, so a vertex's result
// does not depend on which other vertices share its tile. Normals: the cofactor of A's 3x3.
template <std::size_t W, bool kNormals>
PYSKIN_INLINE void lbs_tiles_kernel(const BlendLayout& L, const float* columns, std::size_t begin, std::size_t end,
                                    float* outP, float* outN) {
    typedef lanes_t<W> V;
    for (std::size_t t = begin; t < end; ++t) {
        const std::int32_t* lane = L.tile_vertex.data() + t * W;
        V x, y, z, nx{}, ny{}, nz{};
        const float* tp = L.tile_position.data() + t * 3 * W;
        std::memcpy(&x, tp, sizeof x), std::memcpy(&y, tp + W, sizeof y), std::memcpy(&z, tp + 2 * W, sizeof z);
        if (kNormals) {
            const float* tn = L.tile_normal.data() + t * 3 * W;
            std::memcpy(&nx, tn, sizeof nx), std::memcpy(&ny, tn + W, sizeof ny), std::memcpy(&nz, tn + 2 * W, sizeof nz);
        }
        V a[12];  // A = sum_j w_j M_j per lane: row r, column c at 4r + c
        for (auto& e : a) e = V{};
        for (std::uint32_t e = L.tile_offset[t]; e < L.tile_offset[t + 1]; ++e) {
            const float* m = columns + 16 * static_cast<std::size_t>(L.tile_joint[e]);  // column c, row r at 4c + r
            if constexpr (W == 16) own_register(m);
            V w;
            std::memcpy(&w, L.tile_weight.data() + e * W, sizeof w);
            for (int r = 0; r < 3; ++r)
                for (int c = 0; c < 4; ++c) a[4 * r + c] += w * m[4 * c + r];
        }
        const V X = apply_row(a, x, y, z), Y = apply_row(a + 4, x, y, z), Z = apply_row(a + 8, x, y, z);
        V n[3];
        if (kNormals) cofactor_normal(a, nx, ny, nz, n);
        if constexpr (W == 16) {
#ifdef PYSKIN_HAVE_AVX2_BUILD
            scatter_sixteen(outP, lane, X, Y, Z);
            if (kNormals) scatter_sixteen(outN, lane, n[0], n[1], n[2]);
#else
            static_assert(W != 16, "sixteen-lane tiles exist only in the AVX-512 build");
#endif
        } else {
            scatter_eight(outP, lane, X, Y, Z);
            if (kNormals) scatter_eight(outN, lane, n[0], n[1], n[2]);
        }
    }
}

// LBS for a block of W poses, with lbs_tiles' arithmetic: the same multiply-adds on the same
// operands in the same order (a tile's zero weights add exact zeros), so the same bits.
template <std::size_t W, bool kNormals>
PYSKIN_INLINE void lbs_pose_lanes_kernel(const BlendLayout& L, const lanes_t<W>* A, std::size_t v0, std::size_t v1,
                                         const LaneOutputs& out) {
    typedef lanes_t<W> V;
    const BlendLayout::RowInfluence* inf = L.lbs_influences.data();
    const float* P = L.positions.data();
    const float* N = L.normals.data();
    const char* rows = reinterpret_cast<const char*>(A);
    pose_lane_vertices<W, kNormals>(v0, v1, out, [&](std::size_t i, V* p, V* n) PYSKIN_LAMBDA_INLINE {
        V a[12];  // A = sum_j w_j M_j per pose: row r, column c at 4r + c
        for (auto& v : a) v = V{};
        for (std::uint32_t k = L.vertex_offset[i]; k < L.vertex_offset[i + 1]; ++k) {
            const V* m = reinterpret_cast<const V*>(rows + (W / kPoseLanes) * static_cast<std::size_t>(inf[k].offset));
            if constexpr (W == 8) own_register(m);
            const float w = inf[k].weight;
            for (int e = 0; e < 12; ++e) a[e] += w * m[e];
        }
        const float x = P[3 * i], y = P[3 * i + 1], z = P[3 * i + 2];
        for (int r = 0; r < 3; ++r) p[r] = apply_row(a + 4 * r, x, y, z);
        if (kNormals) cofactor_normal(a, N[3 * i], N[3 * i + 1], N[3 * i + 2], n);
    });
}

// Vertex blocks [b0, b1) for a block of W poses.
template <std::size_t W>
PYSKIN_INLINE void lbs_pose_block_kernel(const BlendLayout& L, const PoseBlock& B, std::size_t b0, std::size_t b1,
                                         const LaneOutputs& out) {
    const std::size_t v0 = b0 * BlendLayout::kBlockVertices;
    const std::size_t v1 = std::min(L.num_vertices, b1 * BlendLayout::kBlockVertices);
    if (out.with_normals) lbs_pose_lanes_kernel<W, true>(L, B.matrix_rows.lanes<W>(), v0, v1, out);
    else lbs_pose_lanes_kernel<W, false>(L, B.matrix_rows.lanes<W>(), v0, v1, out);
}

template <std::size_t W>
PYSKIN_INLINE void lbs_tiles_build(const BlendLayout& L, const float* columns, std::size_t b, std::size_t e,
                                   float* oP, float* oN) {
    if (oN) return lbs_tiles_kernel<W, true>(L, columns, b, e, oP, oN);
    lbs_tiles_kernel<W, false>(L, columns, b, e, oP, oN);
}

// The builds of each kernel: AVX2, AVX-512 (sixteen lanes) and portable.
#ifdef PYSKIN_HAVE_AVX2_BUILD
PYSKIN_TARGET_AVX2 void lbs_tiles_avx2(const BlendLayout& L, const float* columns, std::size_t b, std::size_t e,
                                      float* oP, float* oN) {
    lbs_tiles_build<8>(L, columns, b, e, oP, oN);
}
PYSKIN_TARGET_AVX512 void lbs_tiles_avx512(const BlendLayout& L, const float* columns, std::size_t b, std::size_t e,
                                          float* oP, float* oN) {
    lbs_tiles_build<16>(L, columns, b, e, oP, oN);
}
PYSKIN_TARGET_AVX2 void lbs_pose_block_avx2(const BlendLayout& L, const PoseBlock& B, std::size_t b0, std::size_t b1,
                                            const LaneOutputs& out) {
    lbs_pose_block_kernel<kPoseLanes>(L, B, b0, b1, out);
}
PYSKIN_TARGET_AVX512 void lbs_pose_block_avx512(const BlendLayout& L, const PoseBlock& B, std::size_t b0,
                                                std::size_t b1, const LaneOutputs& out) {
    lbs_pose_block_kernel<kMaxPoseLanes>(L, B, b0, b1, out);
}
#endif
void lbs_tiles_generic(const BlendLayout& L, const float* columns, std::size_t b, std::size_t e, float* oP,
                      float* oN) {
    lbs_tiles_build<8>(L, columns, b, e, oP, oN);
}
void lbs_pose_block_generic(const BlendLayout& L, const PoseBlock& B, std::size_t b0, std::size_t b1,
                            const LaneOutputs& out) {
    lbs_pose_block_kernel<kPoseLanes>(L, B, b0, b1, out);
}

}  // namespace

void lbs_tiles(const BlendLayout& layout, const JointBlend& blend, std::size_t begin, std::size_t end,
               float* out_positions, float* out_normals) {
    const float* columns = blend.matrix_columns.data();
    PYSKIN_RUN_WIDE_BUILD(layout.tile == 16, lbs_tiles, layout, columns, begin, end, out_positions, out_normals);
}

void lbs_pose_block(const BlendLayout& layout, const PoseBlock& poses, std::size_t begin, std::size_t end,
                    const LaneOutputs& out) {
    PYSKIN_RUN_WIDE_BUILD(poses.width == kMaxPoseLanes, lbs_pose_block, layout, poses, begin, end, out);
}

}  // namespace pyskin
