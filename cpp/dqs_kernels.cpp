// DQS kernels (kernels.h): blend unit dual quaternions (signs flipped towards the vertex's
// largest-weight influence, its pivot), normalise, apply the rigid transform to p and n.
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "cpu_features.h"
#include "dual_quaternion.h"
#include "kernels.h"
#include "pose_lanes.h"
#include "simd.h"

namespace pyskin {
namespace {

constexpr std::size_t kLanes = BlendLayout::kLanes;

inline void normalize3(float* n) {
    const float len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (len > 0.0f) {
        const float inv = 1.0f / len;
        n[0] *= inv; n[1] *= inv; n[2] *= inv;
    } else {
        n[0] = n[1] = n[2] = 0.0f;
    }
}

// DQS in blocks of chunks: first blend each lane's dual quaternion, then turn the whole block
// into rigid transforms in a loop with no branches over structure-of-arrays data, which the
// compiler vectorises, then apply them.
constexpr std::size_t kBlockChunks = 16;
constexpr std::size_t kBlock = kBlockChunks * kLanes;

template <class V>
PYSKIN_INLINE void dqs_chunks_kernel(const BlendLayout& L, const float* dual, const float* sign, std::size_t begin,
                                     std::size_t end, float* outP, float* outN) {
    const float* P = L.positions.data();
    const float* N = L.normals.data();
    const std::size_t J = L.num_joints;
    alignas(32) float b[8][kBlock];   // the blended dual quaternions of one block, one row per component
    alignas(32) float r[12][kBlock];  // their rigid transforms, rows 0..2 of a 3x4 matrix
    for (std::size_t c0 = begin; c0 < end; c0 += kBlockChunks) {
        const std::size_t nc = std::min(kBlockChunks, end - c0);
        for (std::size_t cc = 0; cc < nc; ++cc) {
            const std::size_t c = c0 + cc;
            const std::uint32_t count = L.count[c];
            const std::int32_t* jt = L.joints.data() + L.offset[c];
            const float* wt = L.weights.data() + L.offset[c];
            // Influences pointing away from the pivot's rotation are flipped (shortest path).
            const float* flip[kLanes];
            V acc[kLanes];
            for (std::size_t l = 0; l < kLanes; ++l) {
                flip[l] = sign + J * static_cast<std::size_t>(L.pivot[c * kLanes + l]);
                acc[l] = V::zero();
            }
            for (std::uint32_t k = 0; k < count; ++k)
                for (std::size_t l = 0; l < kLanes; ++l) {
                    const std::size_t j = static_cast<std::size_t>(jt[k * kLanes + l]);
                    acc[l].madd(wt[k * kLanes + l] * flip[l][j], V::load(dual + 8 * j));
                }
            for (std::size_t l = 0; l < kLanes; ++l)
                for (int e = 0; e < 8; ++e) b[e][cc * kLanes + l] = acc[l][e];
        }
        const std::size_t n = nc * kLanes;
        for (std::size_t v = 0; v < n; ++v) {
            const float q[8] = {b[0][v], b[1][v], b[2][v], b[3][v], b[4][v], b[5][v], b[6][v], b[7][v]};
            float m[12];
            rigid_from_dual_quaternion(q, m);
            for (int e = 0; e < 12; ++e) r[e][v] = m[e];
        }
        const std::int32_t* lane_vertex = L.vertex.data() + c0 * kLanes;
        for (std::size_t v = 0; v < n; ++v) {
            if (lane_vertex[v] < 0) continue;
            const std::size_t i = static_cast<std::size_t>(lane_vertex[v]);
            const float px = P[3 * i], py = P[3 * i + 1], pz = P[3 * i + 2];
            outP[3 * i + 0] = r[0][v] * px + r[1][v] * py + r[2][v] * pz + r[3][v];
            outP[3 * i + 1] = r[4][v] * px + r[5][v] * py + r[6][v] * pz + r[7][v];
            outP[3 * i + 2] = r[8][v] * px + r[9][v] * py + r[10][v] * pz + r[11][v];
            if (outN) {
                const float nx = N[3 * i], ny = N[3 * i + 1], nz = N[3 * i + 2];
                float* o = outN + 3 * i;
                o[0] = r[0][v] * nx + r[1][v] * ny + r[2][v] * nz;
                o[1] = r[4][v] * nx + r[5][v] * ny + r[6][v] * nz;
                o[2] = r[8][v] * nx + r[9][v] * ny + r[10][v] * nz;
                normalize3(o);
            }
        }
    }
}

// DQS for a block of W poses, with the arithmetic of dqs_chunks.
template <std::size_t W, bool kNormals>
PYSKIN_INLINE void dqs_pose_lanes_kernel(const BlendLayout& L, const PoseBlock& B, std::size_t v0, std::size_t v1,
                                         const LaneOutputs& out) {
    typedef lanes_t<W> V;
    const std::size_t J = L.num_joints;
    const V* D = B.dual_quaternions.lanes<W>();
    const V* S = B.flip_signs.lanes<W>();
    const float* P = L.positions.data();
    const float* N = L.normals.data();
    const BlendLayout::Influence* inf = L.influences.data();
    pose_lane_vertices<W, kNormals>(v0, v1, out, [&](std::size_t i, V* p, V* n) PYSKIN_LAMBDA_INLINE {
        const V* flip = S + J * static_cast<std::size_t>(L.vertex_pivot[i]);
        V b[8];
        for (auto& e : b) e = V{};
        for (std::uint32_t k = L.vertex_offset[i]; k < L.vertex_offset[i + 1]; ++k) {
            const std::size_t j = static_cast<std::size_t>(inf[k].joint);
            const V s = inf[k].weight * flip[j];
            const V* d = D + 8 * j;
            for (int e = 0; e < 8; ++e) b[e] += s * d[e];
        }
        V r[12];
        rigid_from_dual_quaternion(b, r);
        const float px = P[3 * i], py = P[3 * i + 1], pz = P[3 * i + 2];
        for (int c = 0; c < 3; ++c) p[c] = r[4 * c] * px + r[4 * c + 1] * py + r[4 * c + 2] * pz + r[4 * c + 3];
        if (kNormals) {
            const float nx = N[3 * i], ny = N[3 * i + 1], nz = N[3 * i + 2];
            for (int c = 0; c < 3; ++c) n[c] = r[4 * c] * nx + r[4 * c + 1] * ny + r[4 * c + 2] * nz;
            normalize_lanes(n);
        }
    });
}

// Vertex blocks [b0, b1) for a block of W poses.
template <std::size_t W>
PYSKIN_INLINE void dqs_pose_block_kernel(const BlendLayout& L, const PoseBlock& B, std::size_t b0, std::size_t b1,
                                         const LaneOutputs& out) {
    const std::size_t v0 = b0 * BlendLayout::kBlockVertices;
    const std::size_t v1 = std::min(L.num_vertices, b1 * BlendLayout::kBlockVertices);
    if (out.with_normals) dqs_pose_lanes_kernel<W, true>(L, B, v0, v1, out);
    else dqs_pose_lanes_kernel<W, false>(L, B, v0, v1, out);
}

// DQS with stretch (joint_blend.h): one vertex's blend in eight lanes is finished here.
// b: the blended dual quaternion; S: the weighted sum of the stretches, divided here by the
// sum of the weights; p (and n, with kNormals) get the skinned position (and normal, not yet
// normalised): p' = rigid(b) (S p), n' = rotation(b) cof(S) n.
template <bool kNormals, class T>
PYSKIN_INLINE void stretched_vertex(const T* b, T* S, float wsum, const float* P3, const float* N3, T* p, T* n) {
    const float inv = 1.0f / wsum;  // a vertex's weights have a positive sum
    for (int e = 0; e < 9; ++e) S[e] = S[e] * inv;
    T r[12];
    rigid_from_dual_quaternion(b, r);
    const float px = P3[0], py = P3[1], pz = P3[2];
    T q[3];
    for (int c = 0; c < 3; ++c) q[c] = S[3 * c] * px + S[3 * c + 1] * py + S[3 * c + 2] * pz;
    for (int c = 0; c < 3; ++c) p[c] = r[4 * c] * q[0] + r[4 * c + 1] * q[1] + r[4 * c + 2] * q[2] + r[4 * c + 3];
    if (!kNormals) return;
    // cof(S) n with S = [s0 s1 s2] by columns: cross(s1, s2) nx + cross(s2, s0) ny + cross(s0, s1) nz
    const float nx = N3[0], ny = N3[1], nz = N3[2];
    const T s0[3] = {S[0], S[3], S[6]}, s1[3] = {S[1], S[4], S[7]}, s2[3] = {S[2], S[5], S[8]};
    T m[3];
    for (int k = 0; k < 3; ++k) {
        const int k1 = (k + 1) % 3, k2 = (k + 2) % 3;
        m[k] = (s1[k1] * s2[k2] - s1[k2] * s2[k1]) * nx + (s2[k1] * s0[k2] - s2[k2] * s0[k1]) * ny +
               (s0[k1] * s1[k2] - s0[k2] * s1[k1]) * nz;
    }
    for (int c = 0; c < 3; ++c) n[c] = r[4 * c] * m[0] + r[4 * c + 1] * m[1] + r[4 * c + 2] * m[2];
}

// Stretched DQS for a block of W poses (also one pose, in all eight lanes).
template <std::size_t W, bool kNormals>
PYSKIN_INLINE void dqs_stretched_lanes_kernel(const BlendLayout& L, const PoseBlock& B, std::size_t v0,
                                              std::size_t v1, const LaneOutputs& out) {
    typedef lanes_t<W> V;
    const std::size_t J = L.num_joints;
    const V* D = B.dual_quaternions.lanes<W>();
    const V* F = B.flip_signs.lanes<W>();
    const V* ST = B.stretch.lanes<W>();
    const BlendLayout::Influence* inf = L.influences.data();
    pose_lane_vertices<W, kNormals>(v0, v1, out, [&](std::size_t i, V* p, V* n) PYSKIN_LAMBDA_INLINE {
        const V* flip = F + J * static_cast<std::size_t>(L.vertex_pivot[i]);
        V b[8], S[9];
        for (auto& e : b) e = V{};
        for (auto& e : S) e = V{};
        float wsum = 0.0f;
        for (std::uint32_t k = L.vertex_offset[i]; k < L.vertex_offset[i + 1]; ++k) {
            const std::size_t j = static_cast<std::size_t>(inf[k].joint);
            const float w = inf[k].weight;
            const V sw = w * flip[j];
            const V* d = D + 8 * j;
            for (int e = 0; e < 8; ++e) b[e] += sw * d[e];
            const V* st = ST + 9 * j;
            for (int e = 0; e < 9; ++e) S[e] += w * st[e];
            wsum += w;
        }
        stretched_vertex<kNormals>(b, S, wsum, L.positions.data() + 3 * i, L.normals.data() + 3 * i, p, n);
        if (kNormals) {
            normalize_lanes(n);
        }
    });
}

template <std::size_t W>
PYSKIN_INLINE void dqs_stretched_pose_block_kernel(const BlendLayout& L, const PoseBlock& B, std::size_t b0,
                                                   std::size_t b1, const LaneOutputs& out) {
    const std::size_t v0 = b0 * BlendLayout::kBlockVertices;
    const std::size_t v1 = std::min(L.num_vertices, b1 * BlendLayout::kBlockVertices);
    if (out.with_normals) dqs_stretched_lanes_kernel<W, true>(L, B, v0, v1, out);
    else dqs_stretched_lanes_kernel<W, false>(L, B, v0, v1, out);
}

// The builds of each kernel: AVX2 (and AVX-512 for the blocks of sixteen poses) and portable.
#ifdef PYSKIN_HAVE_AVX2_BUILD
PYSKIN_TARGET_AVX2 void dqs_chunks_avx2(const BlendLayout& L, const float* dual, const float* sign, std::size_t b,
                                        std::size_t e, float* oP, float* oN) {
    dqs_chunks_kernel<Float8OneRegister>(L, dual, sign, b, e, oP, oN);
}
PYSKIN_TARGET_AVX2 void dqs_pose_block_avx2(const BlendLayout& L, const PoseBlock& B, std::size_t b0, std::size_t b1,
                                            const LaneOutputs& out) {
    dqs_pose_block_kernel<kPoseLanes>(L, B, b0, b1, out);
}
PYSKIN_TARGET_AVX2 void dqs_stretched_pose_block_avx2(const BlendLayout& L, const PoseBlock& B, std::size_t b0,
                                                      std::size_t b1, const LaneOutputs& out) {
    dqs_stretched_pose_block_kernel<kPoseLanes>(L, B, b0, b1, out);
}
PYSKIN_TARGET_AVX512 void dqs_pose_block_avx512(const BlendLayout& L, const PoseBlock& B, std::size_t b0,
                                                std::size_t b1, const LaneOutputs& out) {
    dqs_pose_block_kernel<kMaxPoseLanes>(L, B, b0, b1, out);
}
PYSKIN_TARGET_AVX512 void dqs_stretched_pose_block_avx512(const BlendLayout& L, const PoseBlock& B, std::size_t b0,
                                                          std::size_t b1, const LaneOutputs& out) {
    dqs_stretched_pose_block_kernel<kMaxPoseLanes>(L, B, b0, b1, out);
}
#endif
void dqs_chunks_generic(const BlendLayout& L, const float* dual, const float* sign, std::size_t b, std::size_t e,
                        float* oP, float* oN) {
    dqs_chunks_kernel<Float8TwoRegisters>(L, dual, sign, b, e, oP, oN);
}
void dqs_pose_block_generic(const BlendLayout& L, const PoseBlock& B, std::size_t b0, std::size_t b1,
                            const LaneOutputs& out) {
    dqs_pose_block_kernel<kPoseLanes>(L, B, b0, b1, out);
}
void dqs_stretched_pose_block_generic(const BlendLayout& L, const PoseBlock& B, std::size_t b0, std::size_t b1,
                                      const LaneOutputs& out) {
    dqs_stretched_pose_block_kernel<kPoseLanes>(L, B, b0, b1, out);
}

}  // namespace

void dqs_chunks(const BlendLayout& layout, const JointBlend& blend, std::size_t begin, std::size_t end,
                float* out_positions, float* out_normals) {
    const float* dual = blend.dual_quaternions.data();
    const float* sign = blend.flip_signs.data();
    PYSKIN_RUN_BUILD(dqs_chunks, layout, dual, sign, begin, end, out_positions, out_normals);
}

void dqs_pose_block(const BlendLayout& layout, const PoseBlock& poses, std::size_t begin, std::size_t end,
                    const LaneOutputs& out) {
    PYSKIN_RUN_WIDE_BUILD(poses.width == kMaxPoseLanes, dqs_pose_block, layout, poses, begin, end, out);
}

void dqs_stretched_pose_block(const BlendLayout& layout, const PoseBlock& poses, std::size_t begin, std::size_t end,
                              const LaneOutputs& out) {
    PYSKIN_RUN_WIDE_BUILD(poses.width == kMaxPoseLanes, dqs_stretched_pose_block, layout, poses, begin, end, out);
}

}  // namespace pyskin
