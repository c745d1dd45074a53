#include "skinning.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <new>
#include <stdexcept>

#include <glm/gtc/quaternion.hpp>

#include "parallel.h"

namespace pyskin {

Method parse_method(const std::string& name) {
    if (name == "lbs") return Method::LBS;
    if (name == "dqs") return Method::DQS;
    throw std::invalid_argument("unknown skinning method '" + name + "' (use 'lbs' or 'dqs')");
}

void prepare_blend(Method method, const std::vector<glm::mat4>& M, JointBlend& out) {
    const std::size_t J = M.size();
    if (method == Method::LBS) {
        out.affine.resize(J * 16);
        for (std::size_t j = 0; j < J; ++j)
            for (int c = 0; c < 4; ++c) {
                for (int r = 0; r < 3; ++r) out.affine[j * 16 + c * 4 + r] = M[j][c][r];  // glm is m[col][row]
                out.affine[j * 16 + c * 4 + 3] = 0.0f;
            }
        return;
    }
    out.dual.resize(J * 8);
    for (std::size_t j = 0; j < J; ++j) {
        const glm::quat q = glm::normalize(glm::quat_cast(glm::mat3(M[j])));
        const glm::vec3 t(M[j][3]);
        // qe = 0.5 * (0, t) * q0
        const float ew = -0.5f * glm::dot(t, glm::vec3(q.x, q.y, q.z));
        const glm::vec3 ev = 0.5f * (q.w * t + glm::cross(t, glm::vec3(q.x, q.y, q.z)));
        float* d = &out.dual[j * 8];
        d[0] = q.w; d[1] = q.x; d[2] = q.y; d[3] = q.z;
        d[4] = ew;  d[5] = ev.x; d[6] = ev.y; d[7] = ev.z;
    }
    // The sign flip towards a vertex's pivot depends only on the pair of joints.
    out.sign.resize(J * J);
    for (std::size_t i = 0; i < J; ++i)
        for (std::size_t j = 0; j < J; ++j) {
            const float* a = &out.dual[i * 8];
            const float* b = &out.dual[j * 8];
            out.sign[i * J + j] = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3] < 0.0f ? -1.0f : 1.0f;
        }
}

BlendLayout make_blend_layout(const Weights& w, const float* positions, const float* normals) {
    constexpr std::size_t L = BlendLayout::kLanes;
    BlendLayout out;
    out.num_vertices = w.num_vertices();
    out.num_joints = w.num_joints;
    out.offset.push_back(0);
    out.block.push_back(0);
    out.tile_offset.push_back(0);
    out.tile_block.push_back(0);
    std::vector<std::vector<std::int32_t>> by_count;
    for (std::size_t b0 = 0; b0 < out.num_vertices; b0 += BlendLayout::kBlockVertices) {
        const std::size_t b1 = std::min(out.num_vertices, b0 + BlendLayout::kBlockVertices);
        // This block's vertices by influence count (stable: ascending index within a count).
        for (auto& v : by_count) v.clear();
        for (std::size_t i = b0; i < b1; ++i) {
            const std::size_t c = w.offsets[i + 1] - w.offsets[i];
            if (c >= by_count.size()) by_count.resize(c + 1);
            by_count[c].push_back(static_cast<std::int32_t>(i));
        }
        for (std::size_t c = 0; c < by_count.size(); ++c) {
            const auto& verts = by_count[c];
            for (std::size_t first = 0; first < verts.size(); first += L) {
                out.count.push_back(static_cast<std::uint32_t>(c));
                const std::size_t base = out.joints.size();
                out.joints.resize(base + c * L, 0);
                out.weights.resize(base + c * L, 0.0f);
                for (std::size_t lane = 0; lane < L; ++lane) {
                    const bool real = first + lane < verts.size();
                    const std::int32_t v = real ? verts[first + lane] : -1;
                    out.vertex.push_back(v);
                    std::int32_t pivot = 0;
                    if (real) {
                        float largest = -1.0f;
                        for (std::uint32_t k = w.offsets[v], e = 0; k < w.offsets[v + 1]; ++k, ++e) {
                            out.joints[base + e * L + lane] = w.joints[k];
                            out.weights[base + e * L + lane] = w.weights[k];
                            if (w.weights[k] > largest) largest = w.weights[k], pivot = w.joints[k];  // ties: lowest
                        }
                    }
                    out.pivot.push_back(pivot);
                }
                out.offset.push_back(static_cast<std::uint32_t>(out.joints.size()));
            }
        }
        out.block.push_back(static_cast<std::uint32_t>(out.count.size()));

        // Joint tiles: the block's vertices sorted by their joint set (then index).
        std::vector<std::int32_t> order;
        for (std::size_t i = b0; i < b1; ++i) order.push_back(static_cast<std::int32_t>(i));
        auto joints_of = [&](std::int32_t v) {
            return std::make_pair(w.joints.begin() + w.offsets[v], w.joints.begin() + w.offsets[v + 1]);
        };
        std::stable_sort(order.begin(), order.end(), [&](std::int32_t a, std::int32_t b) {
            const auto ja = joints_of(a), jb = joints_of(b);
            return std::lexicographical_compare(ja.first, ja.second, jb.first, jb.second);
        });
        constexpr std::size_t T = BlendLayout::kTile;
        for (std::size_t first = 0; first < order.size(); first += T) {
            const std::size_t n = std::min(T, order.size() - first);
            std::vector<std::int32_t> uni;
            for (std::size_t l = 0; l < n; ++l) {
                const auto js = joints_of(order[first + l]);
                uni.insert(uni.end(), js.first, js.second);
            }
            std::sort(uni.begin(), uni.end());
            uni.erase(std::unique(uni.begin(), uni.end()), uni.end());
            const std::size_t base = out.tile_joint.size();
            out.tile_joint.insert(out.tile_joint.end(), uni.begin(), uni.end());
            out.tile_weight.resize(out.tile_joint.size() * T, 0.0f);
            for (std::size_t l = 0; l < T; ++l) {
                const std::int32_t v = l < n ? order[first + l] : -1;
                out.tile_vertex.push_back(v);
                if (v < 0) continue;
                for (std::uint32_t k = w.offsets[v]; k < w.offsets[v + 1]; ++k) {
                    const std::size_t e = static_cast<std::size_t>(
                        std::lower_bound(uni.begin(), uni.end(), w.joints[k]) - uni.begin());
                    out.tile_weight[(base + e) * T + l] = w.weights[k];
                }
            }
            out.tile_offset.push_back(static_cast<std::uint32_t>(out.tile_joint.size()));
        }
        out.tile_block.push_back(static_cast<std::uint32_t>(out.tile_offset.size() - 1));
    }
    out.positions.assign(positions, positions + 3 * out.num_vertices);
    out.normals.assign(normals, normals + 3 * out.num_vertices);
    // The tiles' bind pose in structure-of-arrays form: the tile kernel loads it, no gathers.
    {
        constexpr std::size_t T = BlendLayout::kTile;
        const std::size_t tiles = out.tile_vertex.size() / T;
        out.tile_position.resize(tiles * 3 * T);
        out.tile_normal.resize(tiles * 3 * T);
        for (std::size_t t = 0; t < tiles; ++t)
            for (std::size_t l = 0; l < T; ++l) {
                const std::size_t i = static_cast<std::size_t>(std::max(out.tile_vertex[t * T + l], 0));
                for (std::size_t c = 0; c < 3; ++c) {
                    out.tile_position[(t * 3 + c) * T + l] = positions[3 * i + c];
                    out.tile_normal[(t * 3 + c) * T + l] = normals[3 * i + c];
                }
            }
    }
    out.vertex_offset.assign(w.offsets.begin(), w.offsets.end());
    out.influences.resize(w.joints.size());
    out.vertex_pivot.assign(out.num_vertices, 0);
    for (std::size_t i = 0; i < out.num_vertices; ++i) {
        float largest = -1.0f;
        for (std::uint32_t k = w.offsets[i]; k < w.offsets[i + 1]; ++k) {
            out.influences[k] = {w.joints[k], w.weights[k]};
            if (w.weights[k] > largest) largest = w.weights[k], out.vertex_pivot[i] = w.joints[k];  // ties: lowest
        }
    }
    return out;
}

namespace {

inline void normalize3(float* n) {
    const float len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (len > 0.0f) {
        const float inv = 1.0f / len;
        n[0] *= inv; n[1] *= inv; n[2] *= inv;
    } else {
        n[0] = n[1] = n[2] = 0.0f;
    }
}

// Eight floats of SIMD through the GCC/Clang vector extension, in two forms: one 256-bit
// register (for the AVX2 + FMA build of the kernels) and a pair of 128-bit ones (SSE2 on any
// x86-64, NEON on arm64), which compilers handle far better than a 256-bit type split up.
typedef float f4 __attribute__((vector_size(16)));
typedef float f8 __attribute__((vector_size(32)));

#define PYSKIN_INLINE __attribute__((always_inline)) inline
#define PYSKIN_LAMBDA_INLINE __attribute__((always_inline))  // so it compiles inside its caller's AVX2 build

struct Wide8 {  // one 256-bit register
    f8 v;
    static PYSKIN_INLINE Wide8 zero() { return {f8{0, 0, 0, 0, 0, 0, 0, 0}}; }
    static PYSKIN_INLINE Wide8 load(const float* p) {
        Wide8 r;
        std::memcpy(&r.v, p, sizeof r.v);
        return r;
    }
    PYSKIN_INLINE void madd(float s, const Wide8& x) { v += s * x.v; }
    PYSKIN_INLINE float operator[](int i) const { return v[i]; }
};

struct Pair8 {  // two 128-bit registers
    f4 lo, hi;
    static PYSKIN_INLINE Pair8 zero() { return {f4{0, 0, 0, 0}, f4{0, 0, 0, 0}}; }
    static PYSKIN_INLINE Pair8 load(const float* p) {
        Pair8 r;
        std::memcpy(&r.lo, p, sizeof r.lo);
        std::memcpy(&r.hi, p + 4, sizeof r.hi);
        return r;
    }
    PYSKIN_INLINE void madd(float s, const Pair8& x) {
        const f4 b = {s, s, s, s};
        lo += b * x.lo;
        hi += b * x.hi;
    }
    PYSKIN_INLINE float operator[](int i) const { return i < 4 ? lo[i] : hi[i - 4]; }
};

constexpr std::size_t kLanes = BlendLayout::kLanes;

PYSKIN_INLINE f8 sqrt8(f8 v) {
    for (int i = 0; i < 8; ++i) v[i] = std::sqrt(v[i]);  // correctly rounded, like std::sqrt
    return v;
}

// Three rows of eight floats (x, y, z of a tile's lanes).
PYSKIN_INLINE void load_xyz(const float* p, f8& x, f8& y, f8& z) {
    std::memcpy(&x, p, sizeof x);
    std::memcpy(&y, p + 8, sizeof y);
    std::memcpy(&z, p + 16, sizeof z);
}

// A 4 x 4 transpose of rows a, b, c, d.
PYSKIN_INLINE void transpose4(f4& a, f4& b, f4& c, f4& d) {
    const f4 t0 = __builtin_shufflevector(a, b, 0, 4, 1, 5), t1 = __builtin_shufflevector(a, b, 2, 6, 3, 7);
    const f4 t2 = __builtin_shufflevector(c, d, 0, 4, 1, 5), t3 = __builtin_shufflevector(c, d, 2, 6, 3, 7);
    a = __builtin_shufflevector(t0, t2, 0, 1, 4, 5);
    b = __builtin_shufflevector(t0, t2, 2, 3, 6, 7);
    c = __builtin_shufflevector(t1, t3, 0, 1, 4, 5);
    d = __builtin_shufflevector(t1, t3, 2, 3, 6, 7);
}

// Lane l's (x, y, z) to out[3 v .. 3 v + 2] for its vertex v (skipped for -1), 12 bytes per
// lane so that no neighbouring vertex is touched.
PYSKIN_INLINE void scatter_xyz(float* out, const std::int32_t* lane, const f8& x, const f8& y, const f8& z) {
    const f4 zero4{0, 0, 0, 0};
    f4 r[8] = {__builtin_shufflevector(x, x, 0, 1, 2, 3), __builtin_shufflevector(y, y, 0, 1, 2, 3),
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

// A row (a0, a1, a2, a3) of a blended matrix applied to (x, y, z, 1), written so that every
// build contracts it to the same three multiply-adds: a0 x + (a1 y + (a2 z + a3)).
template <class S, class T>
PYSKIN_INLINE f8 apply_row(const T* a, S x, S y, S z) {
    return ((a[3] + a[2] * z) + a[1] * y) + a[0] * x;
}

// The unit normal cof(A3) n = n.x * (a1 x a2) + n.y * (a2 x a0) + n.z * (a0 x a1), a_k the
// columns of the blended 3x3 in a (row r, column c at 4r + c); zero where it vanishes.
template <class S>
PYSKIN_INLINE void cofactor_normal(const f8* a, S nx, S ny, S nz, f8* n) {
    auto cross = [](const f8* u, const f8* v, f8* o) {
        o[0] = u[1] * v[2] - v[1] * u[2];
        o[1] = u[2] * v[0] - v[2] * u[0];
        o[2] = u[0] * v[1] - v[0] * u[1];
    };
    const f8 c0[3] = {a[0], a[4], a[8]}, c1[3] = {a[1], a[5], a[9]}, c2[3] = {a[2], a[6], a[10]};
    f8 k12[3], k20[3], k01[3];
    cross(c1, c2, k12);
    cross(c2, c0, k20);
    cross(c0, c1, k01);
    for (int r = 0; r < 3; ++r) n[r] = nx * k12[r] + ny * k20[r] + nz * k01[r];
    const f8 len = sqrt8(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    const f8 inv = len > 0.0f ? 1.0f / len : f8{0, 0, 0, 0, 0, 0, 0, 0};
    for (int r = 0; r < 3; ++r) n[r] *= inv;
}

// LBS over joint tiles [begin, end), one pose, the tile's vertices in the lanes: per lane
// A = sum over the tile's joints of w_j M_j (12 multiply-adds each, the joint's matrix
// broadcast to all lanes), then p' = A p. Zero weights add exact zeros, so a vertex's result
// does not depend on which other vertices share its tile. Normals: the cofactor of A's 3x3.
template <bool kNormals>
PYSKIN_INLINE void lbs_tiles(const BlendLayout& L, const float* affine, std::size_t begin, std::size_t end,
                             float* outP, float* outN) {
    constexpr std::size_t T = BlendLayout::kTile;
    const f8 zero{0, 0, 0, 0, 0, 0, 0, 0};
    for (std::size_t t = begin; t < end; ++t) {
        const std::int32_t* lane = L.tile_vertex.data() + t * T;
        f8 x, y, z, nx = zero, ny = zero, nz = zero;
        load_xyz(L.tile_position.data() + t * 3 * T, x, y, z);
        if (kNormals) load_xyz(L.tile_normal.data() + t * 3 * T, nx, ny, nz);
        f8 a[12];  // A = sum_j w_j M_j per lane: row r, column c at 4r + c
        for (auto& e : a) e = zero;
        for (std::uint32_t e = L.tile_offset[t]; e < L.tile_offset[t + 1]; ++e) {
            const float* m = affine + 16 * static_cast<std::size_t>(L.tile_joint[e]);  // column c, row r at 4c + r
            f8 w;
            std::memcpy(&w, L.tile_weight.data() + e * T, sizeof w);
            for (int r = 0; r < 3; ++r)
                for (int c = 0; c < 4; ++c) a[4 * r + c] += w * m[4 * c + r];
        }
        const f8 X = apply_row(a, x, y, z), Y = apply_row(a + 4, x, y, z), Z = apply_row(a + 8, x, y, z);
        scatter_xyz(outP, lane, X, Y, Z);
        if (!kNormals) continue;
        f8 n[3];
        cofactor_normal(a, nx, ny, nz, n);
        scatter_xyz(outN, lane, n[0], n[1], n[2]);
    }
}

// DQS in blocks of chunks: first blend each lane's dual quaternion, then turn the whole block
// into rigid transforms in a loop with no branches over structure-of-arrays data, which the
// compiler vectorises, then apply them.
constexpr std::size_t kBlockChunks = 16;
constexpr std::size_t kBlock = kBlockChunks * kLanes;

template <class V>
PYSKIN_INLINE void dqs_chunks(const BlendLayout& L, const float* dual, const float* sign, const float* P, const float* N,
                std::size_t begin, std::size_t end, float* outP, float* outN) {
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
            const float len2 = b[0][v] * b[0][v] + b[1][v] * b[1][v] + b[2][v] * b[2][v] + b[3][v] * b[3][v];
            // len2 > 0 for real lanes: the pivot's own term has a positive weight and every other
            // term was flipped to lean its way. The max() keeps padding lanes finite, branch-free.
            const float inv = 1.0f / std::sqrt(std::max(len2, 1e-30f));
            const float w0 = b[0][v] * inv, x = b[1][v] * inv, y = b[2][v] * inv, z = b[3][v] * inv;
            const float we = b[4][v] * inv, ex = b[5][v] * inv, ey = b[6][v] * inv, ez = b[7][v] * inv;
            r[0][v] = 1 - 2 * (y * y + z * z); r[1][v] = 2 * (x * y - w0 * z); r[2][v] = 2 * (x * z + w0 * y);
            r[4][v] = 2 * (x * y + w0 * z); r[5][v] = 1 - 2 * (x * x + z * z); r[6][v] = 2 * (y * z - w0 * x);
            r[8][v] = 2 * (x * z - w0 * y); r[9][v] = 2 * (y * z + w0 * x); r[10][v] = 1 - 2 * (x * x + y * y);
            // t = 2 * vec(qe * conj(q0)) = 2 * (w0 * ve - we * v0 + v0 x ve)
            r[3][v] = 2 * (w0 * ex - we * x + (y * ez - z * ey));
            r[7][v] = 2 * (w0 * ey - we * y + (z * ex - x * ez));
            r[11][v] = 2 * (w0 * ez - we * z + (x * ey - y * ex));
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

// ---- The batch kernels: eight poses side by side, one per lane ----
// Lane p of every vector belongs to pose p of a block of eight. A vertex's influences are read
// once per block, every multiply-add does useful work for eight poses and no lane needs a
// gather. Each pose's sums run in exactly the order of the one-pose kernels above (same
// multiply-adds, same operands), so a vertex comes out bit for bit the same either way.
// The 3 x 8 results of eight consecutive vertices are transposed into the (pose, vertex, xyz)
// output with 4 x 4 shuffles.
constexpr std::size_t kPoseLanes = 8;
// One lane per pose. alignas: outside an AVX build GCC gives 32-byte vector types only 16-byte
// alignment, while the AVX2 kernels load them with aligned instructions.
struct alignas(32) F8 {
    f8 v;
};

// A fixed array of F8 in 32-byte aligned memory.
class F8Array {
public:
    F8Array() = default;
    F8Array(const F8Array&) = delete;
    F8Array& operator=(const F8Array&) = delete;
    ~F8Array() { release(); }
    void resize(std::size_t n) {
        release();
        if (n == 0) return;
        p_ = static_cast<F8*>(::operator new(n * sizeof(F8), std::align_val_t(alignof(F8))));
        std::memset(static_cast<void*>(p_), 0, n * sizeof(F8));  // F8 is trivial: zeroed memory is n zero F8s
    }
    F8& operator[](std::size_t i) { return p_[i]; }
    const F8* data() const { return p_; }

private:
    void release() {
        if (p_) ::operator delete(p_, std::align_val_t(alignof(F8)));
        p_ = nullptr;
    }
    F8* p_ = nullptr;
};

// Per-joint data of a block of eight poses, lane p from pose p (padding lanes repeat a pose).
struct PoseBlock {
    F8Array affine;  // (J, 12) row r, column c of M_j at 4r + c (LBS)
    F8Array dual;    // (J, 8) as JointBlend::dual (DQS)
    F8Array sign;    // (J, J) as JointBlend::sign (DQS)
};

PYSKIN_INLINE f4 load4(const float* p) {
    f4 r;
    std::memcpy(&r, p, sizeof r);
    return r;
}

// buf[3 t + c][p] (component c of vertex first + t in pose p) -> out[p][3 (first + t) + c], for
// t < count and the first `lanes` poses.
PYSKIN_INLINE void write_tile(const float (*buf)[kPoseLanes], std::size_t count, std::size_t first,
                              float* const* out, std::size_t lanes) {
    if (count == kPoseLanes) {
        for (std::size_t h = 0; h < kPoseLanes; h += 4)
            for (std::size_t rb = 0; rb < 3 * kPoseLanes; rb += 4) {
                f4 c[4] = {load4(buf[rb] + h), load4(buf[rb + 1] + h), load4(buf[rb + 2] + h), load4(buf[rb + 3] + h)};
                transpose4(c[0], c[1], c[2], c[3]);
                for (std::size_t i = 0; i < 4 && h + i < lanes; ++i)
                    std::memcpy(out[h + i] + 3 * first + rb, &c[i], sizeof(f4));
            }
        return;
    }
    for (std::size_t p = 0; p < lanes; ++p)
        for (std::size_t t = 0; t < count; ++t)
            for (std::size_t c = 0; c < 3; ++c) out[p][3 * (first + t) + c] = buf[3 * t + c][p];
}

PYSKIN_INLINE void store8(float* dst, const f8& v) { std::memcpy(dst, &v, sizeof v); }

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
            f8 p[3], n[3];
            vertex(first + t, p, n);
            for (int c = 0; c < 3; ++c) store8(bufP[3 * t + c], p[c]);
            if (kNormals)
                for (int c = 0; c < 3; ++c) store8(bufN[3 * t + c], n[c]);
        }
        write_tile(bufP, count, first, out, lanes);
        if (kNormals) write_tile(bufN, count, first, outN, lanes);
    }
}

// LBS for a block of eight poses, with lbs_tiles' arithmetic: the same multiply-adds on the
// same operands in the same order (a tile's zero weights add exact zeros), so the same bits.
template <bool kNormals>
PYSKIN_INLINE void lbs_pose_lanes(const BlendLayout& L, const F8* A, const float* P, const float* N, std::size_t v0,
                                  std::size_t v1, float* const* out, float* const* outN, std::size_t lanes) {
    const BlendLayout::Influence* inf = L.influences.data();
    pose_lane_vertices<kNormals>(v0, v1, out, outN, lanes, [&](std::size_t i, f8* p, f8* n) PYSKIN_LAMBDA_INLINE {
        f8 a[12];  // A = sum_j w_j M_j per pose: row r, column c at 4r + c
        for (auto& v : a) v = f8{0, 0, 0, 0, 0, 0, 0, 0};
        for (std::uint32_t k = L.vertex_offset[i]; k < L.vertex_offset[i + 1]; ++k) {
            const F8* m = A + 12 * static_cast<std::size_t>(inf[k].joint);
            const float w = inf[k].weight;
            for (int e = 0; e < 12; ++e) a[e] += w * m[e].v;
        }
        const float x = P[3 * i], y = P[3 * i + 1], z = P[3 * i + 2];
        for (int r = 0; r < 3; ++r) p[r] = apply_row(a + 4 * r, x, y, z);
        if (kNormals) cofactor_normal(a, N[3 * i], N[3 * i + 1], N[3 * i + 2], n);
    });
}

// DQS for a block of eight poses, with the arithmetic of dqs_chunks.
template <bool kNormals>
PYSKIN_INLINE void dqs_pose_lanes(const BlendLayout& L, const F8* D, const F8* S, const float* P, const float* N,
                                  std::size_t v0, std::size_t v1, float* const* out, float* const* outN,
                                  std::size_t lanes) {
    const std::size_t J = L.num_joints;
    const BlendLayout::Influence* inf = L.influences.data();
    pose_lane_vertices<kNormals>(v0, v1, out, outN, lanes, [&](std::size_t i, f8* p, f8* n) PYSKIN_LAMBDA_INLINE {
        const f8 zero{0, 0, 0, 0, 0, 0, 0, 0};
        const F8* flip = S + J * static_cast<std::size_t>(L.vertex_pivot[i]);
        f8 b[8];
        for (auto& e : b) e = zero;
        for (std::uint32_t k = L.vertex_offset[i]; k < L.vertex_offset[i + 1]; ++k) {
            const std::size_t j = static_cast<std::size_t>(inf[k].joint);
            const f8 s = inf[k].weight * flip[j].v;
            const F8* d = D + 8 * j;
            for (int e = 0; e < 8; ++e) b[e] += s * d[e].v;
        }
        const f8 len2 = b[0] * b[0] + b[1] * b[1] + b[2] * b[2] + b[3] * b[3];
        const f8 inv = 1.0f / sqrt8(len2 < 1e-30f ? f8{} + 1e-30f : len2);
        const f8 w0 = b[0] * inv, x = b[1] * inv, y = b[2] * inv, z = b[3] * inv;
        const f8 we = b[4] * inv, ex = b[5] * inv, ey = b[6] * inv, ez = b[7] * inv;
        f8 r[12];
        r[0] = 1 - 2 * (y * y + z * z); r[1] = 2 * (x * y - w0 * z); r[2] = 2 * (x * z + w0 * y);
        r[4] = 2 * (x * y + w0 * z); r[5] = 1 - 2 * (x * x + z * z); r[6] = 2 * (y * z - w0 * x);
        r[8] = 2 * (x * z - w0 * y); r[9] = 2 * (y * z + w0 * x); r[10] = 1 - 2 * (x * x + y * y);
        r[3] = 2 * (w0 * ex - we * x + (y * ez - z * ey));
        r[7] = 2 * (w0 * ey - we * y + (z * ex - x * ez));
        r[11] = 2 * (w0 * ez - we * z + (x * ey - y * ex));
        const float px = P[3 * i], py = P[3 * i + 1], pz = P[3 * i + 2];
        for (int c = 0; c < 3; ++c) p[c] = r[4 * c] * px + r[4 * c + 1] * py + r[4 * c + 2] * pz + r[4 * c + 3];
        if (kNormals) {
            const float nx = N[3 * i], ny = N[3 * i + 1], nz = N[3 * i + 2];
            for (int c = 0; c < 3; ++c) n[c] = r[4 * c] * nx + r[4 * c + 1] * ny + r[4 * c + 2] * nz;
            const f8 len = sqrt8(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
            const f8 ninv = len > 0.0f ? 1.0f / len : zero;
            for (int c = 0; c < 3; ++c) n[c] *= ninv;
        }
    });
}

// Blocks [b0, b1) of the layout for a block of eight poses.
PYSKIN_INLINE void pose_lanes(Method method, const BlendLayout& L, const PoseBlock& B, const float* P,
                              const float* N, std::size_t b0, std::size_t b1, float* const* out, float* const* outN,
                              std::size_t lanes) {
    const std::size_t v0 = b0 * BlendLayout::kBlockVertices;
    const std::size_t v1 = std::min(L.num_vertices, b1 * BlendLayout::kBlockVertices);
    if (method == Method::LBS) {
        if (outN) return lbs_pose_lanes<true>(L, B.affine.data(), P, N, v0, v1, out, outN, lanes);
        return lbs_pose_lanes<false>(L, B.affine.data(), P, N, v0, v1, out, outN, lanes);
    }
    if (outN) return dqs_pose_lanes<true>(L, B.dual.data(), B.sign.data(), P, N, v0, v1, out, outN, lanes);
    dqs_pose_lanes<false>(L, B.dual.data(), B.sign.data(), P, N, v0, v1, out, outN, lanes);
}

// The two builds of each kernel, and the choice between them, made once per process.
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define PYSKIN_HAVE_AVX2_BUILD 1
__attribute__((target("avx2,fma"))) void lbs_avx2(const BlendLayout& L, const float* affine, std::size_t b,
                                                  std::size_t e, float* oP, float* oN) {
    if (oN) return lbs_tiles<true>(L, affine, b, e, oP, oN);
    lbs_tiles<false>(L, affine, b, e, oP, oN);
}
__attribute__((target("avx2,fma"))) void dqs_avx2(const BlendLayout& L, const float* dual, const float* sign,
                                                  const float* P, const float* N, std::size_t b, std::size_t e,
                                                  float* oP, float* oN) {
    dqs_chunks<Wide8>(L, dual, sign, P, N, b, e, oP, oN);
}
__attribute__((target("avx2,fma"))) void poses_avx2(Method m, const BlendLayout& L, const PoseBlock& B,
                                                    const float* P, const float* N, std::size_t b0, std::size_t b1,
                                                    float* const* o, float* const* oN, std::size_t lanes) {
    pose_lanes(m, L, B, P, N, b0, b1, o, oN, lanes);
}
bool cpu_has_avx2_fma() {
    // PYSKIN_SIMD=generic forces the portable build, so tests can check it on any machine.
    static const bool yes = [] {
        const char* force = std::getenv("PYSKIN_SIMD");
        if (force && std::string(force) == "generic") return false;
        __builtin_cpu_init();
        return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    }();
    return yes;
}
#else
constexpr bool cpu_has_avx2_fma() { return false; }
#endif

void lbs_generic(const BlendLayout& L, const float* affine, std::size_t b, std::size_t e, float* oP, float* oN) {
    if (oN) return lbs_tiles<true>(L, affine, b, e, oP, oN);
    lbs_tiles<false>(L, affine, b, e, oP, oN);
}
void dqs_generic(const BlendLayout& L, const float* dual, const float* sign, const float* P, const float* N,
                 std::size_t b, std::size_t e, float* oP, float* oN) {
    dqs_chunks<Pair8>(L, dual, sign, P, N, b, e, oP, oN);
}
void poses_generic(Method m, const BlendLayout& L, const PoseBlock& B, const float* P, const float* N,
                   std::size_t b0, std::size_t b1, float* const* o, float* const* oN, std::size_t lanes) {
    pose_lanes(m, L, B, P, N, b0, b1, o, oN, lanes);
}

// Blocks [b0, b1) of the layout for a block of eight poses (the batch path).
void skin_pose_block(Method m, const BlendLayout& L, const PoseBlock& B, const float* P, const float* N,
                     std::size_t b0, std::size_t b1, float* const* o, float* const* oN, std::size_t lanes) {
#ifdef PYSKIN_HAVE_AVX2_BUILD
    if (cpu_has_avx2_fma()) return poses_avx2(m, L, B, P, N, b0, b1, o, oN, lanes);
#endif
    poses_generic(m, L, B, P, N, b0, b1, o, oN, lanes);
}

// From this many poses a batch puts poses in the lanes: below a full block of eight, lanes
// would compute padding, and pose by pose over joint tiles is faster (Model1 N = 4 LBS on one
// thread: 0.32 ms in the lanes, 0.16 ms pose by pose).
constexpr std::size_t kMinPoseLanes = 8;

// Work is handed to other threads only when it is large enough to pay for the hand-off (a
// worker takes tens of microseconds to wake on a VM, longer when its core is busy). Work is
// counted in LBS influences: a vertex-pose with k influences counts k for LBS and 3k for DQS,
// which costs about three times as much (Model1, one pose on one thread: 41 and 136 us).
// Below kDefaultMinParallelWork a call runs on the calling thread alone. Measured on an
// Intel Xeon with 2 vCPUs: on an idle machine two threads gain 1.1-1.3x for LBS from ~20k and
// 1.3-1.5x for DQS from ~35k; but right after a numpy matmul a one-pose LBS of Model1 (75k)
// took 0.17 ms on the pool against 0.09 ms inline. 100k keeps that one inline and splits its
// DQS (225k). `python -m benchmarks --only threads` measures both again on the machine at
// hand; PYSKIN_MIN_PARALLEL_WORK overrides the cut-off (read once) for such measurements.
constexpr std::size_t kDefaultMinParallelWork = 100000;
// Items the work is cut into per thread, at least: threads take them one at a time, so a
// thread that starts late (its core busy) leaves its share to the others.
constexpr std::size_t kItemsPerThread = 8;

std::size_t min_parallel_work() {
    static const std::size_t value = [] {
        const char* v = std::getenv("PYSKIN_MIN_PARALLEL_WORK");
        char* end = nullptr;
        const unsigned long long n = v ? std::strtoull(v, &end, 10) : 0;
        return v && end != v && *end == '\0' ? static_cast<std::size_t>(n) : kDefaultMinParallelWork;
    }();
    return value;
}

// Threads worth using for `influences` vertex-influences of work.
int threads_for(Method method, std::size_t influences, int threads) {
    const std::size_t work = method == Method::DQS ? 3 * influences : influences;
    return work < min_parallel_work() ? 1 : resolve_threads(threads);
}

}  // namespace

void skin_blocks(Method method, const BlendLayout& layout, const JointBlend& blend, std::size_t begin,
                 std::size_t end, float* out_positions, float* out_normals) {
    const float* positions = layout.positions.data();
    const float* normals = layout.normals.data();
    if (method == Method::LBS) {
        const float* a = blend.affine.data();
        const std::size_t b = layout.tile_block[begin], e = layout.tile_block[end];
        if (cpu_has_avx2_fma()) return lbs_avx2(layout, a, b, e, out_positions, out_normals);
        return lbs_generic(layout, a, b, e, out_positions, out_normals);
    }
    const float* d = blend.dual.data();
    const float* g = blend.sign.data();
    const std::size_t b = layout.block[begin], e = layout.block[end];
    if (cpu_has_avx2_fma()) return dqs_avx2(layout, d, g, positions, normals, b, e, out_positions, out_normals);
    dqs_generic(layout, d, g, positions, normals, b, e, out_positions, out_normals);
}

void skin(Method method, const BlendLayout& layout, const JointBlend& blend, float* out_positions, float* out_normals,
          int threads) {
    // Items are blocks of vertices: no two threads write the same cache lines.
    const std::size_t B = layout.block.size() - 1;
    run_parallel(B, threads_for(method, layout.influences.size(), threads), [&](std::size_t b, int) {
        skin_blocks(method, layout, blend, b, b + 1, out_positions, out_normals);
    });
}

void skin_batch(Method method, const Skeleton& skeleton, const BlendLayout& layout, const float* poses,
                std::size_t num_poses, const glm::vec3& root_translation, float* out, float* out_normals, int threads) {
    const float* positions = layout.positions.data();
    const float* normals = layout.normals.data();
    const std::size_t J = skeleton.num_joints();
    const std::size_t V = layout.num_vertices;
    const std::size_t B = layout.block.size() - 1;
    for (std::size_t i = 0; i < num_poses * J * 3; ++i)
        if (!std::isfinite(poses[i]))
            throw std::invalid_argument("pose " + std::to_string(i / (J * 3)) + ", joint " +
                                        std::to_string(i / 3 % J) + ": rotation angles must be finite");
    const int t = threads_for(method, num_poses * layout.influences.size(), threads);
    constexpr std::size_t kNone = static_cast<std::size_t>(-1);
    // What a thread keeps between its items: the pose (or block of poses) it last prepared.
    struct Scratch {
        Pose pose;
        std::vector<glm::mat4> mats;
        JointBlend blend;
        PoseBlock block;
        std::size_t prepared = kNone;
    };
    std::unique_ptr<Scratch[]> scratch(new Scratch[static_cast<std::size_t>(t)]);
    auto prepare = [&](std::size_t n, Scratch& s) {
        const float* p = poses + n * J * 3;
        s.pose.rotations.resize(J);
        s.pose.root_translation = root_translation;
        for (std::size_t j = 0; j < J; ++j) s.pose.rotations[j] = glm::vec3(p[3 * j], p[3 * j + 1], p[3 * j + 2]);
        skeleton.skinning_matrices(s.pose, s.mats);
        prepare_blend(method, s.mats, s.blend);
    };
    if (num_poses < kMinPoseLanes) {
        // Pose by pose, each cut into blocks of vertices: items are (pose, block).
        run_parallel(num_poses * B, t, [&](std::size_t item, int slot) {
            Scratch& s = scratch[static_cast<std::size_t>(slot)];
            const std::size_t n = item / B, b = item % B;
            if (s.prepared != n) prepare(n, s), s.prepared = n;
            skin_blocks(method, layout, s.blend, b, b + 1, out + n * V * 3,
                        out_normals ? out_normals + n * V * 3 : nullptr);
        });
        return;
    }
    // Blocks of eight poses in the lanes. Items are (pose block, segment of vertex blocks):
    // one segment per pose block when there are enough of those, else as many as give every
    // thread kItemsPerThread items.
    const std::size_t blocks = (num_poses + kPoseLanes - 1) / kPoseLanes;
    const std::size_t want = kItemsPerThread * static_cast<std::size_t>(t);
    const std::size_t segments = t == 1 ? 1 : std::min(B, (want + blocks - 1) / blocks);
    run_parallel(blocks * segments, t, [&](std::size_t item, int slot) {
        Scratch& s = scratch[static_cast<std::size_t>(slot)];
        const std::size_t nb = item / segments, seg = item % segments;
        const std::size_t first = nb * kPoseLanes;
        const std::size_t lanes = std::min(kPoseLanes, num_poses - first);
        PoseBlock& block = s.block;
        if (s.prepared == kNone) {
            block.affine.resize(method == Method::LBS ? J * 12 : 0);
            block.dual.resize(method == Method::DQS ? J * 8 : 0);
            block.sign.resize(method == Method::DQS ? J * J : 0);
        }
        if (s.prepared != nb) {
            for (std::size_t p = 0; p < kPoseLanes; ++p) {
                prepare(first + std::min(p, lanes - 1), s);  // padding repeats a pose
                if (method == Method::LBS) {
                    for (std::size_t j = 0; j < J; ++j)
                        for (std::size_t r = 0; r < 3; ++r)
                            for (std::size_t c = 0; c < 4; ++c)
                                block.affine[j * 12 + 4 * r + c].v[p] = s.blend.affine[j * 16 + 4 * c + r];
                } else {
                    for (std::size_t k = 0; k < J * 8; ++k) block.dual[k].v[p] = s.blend.dual[k];
                    for (std::size_t k = 0; k < J * J; ++k) block.sign[k].v[p] = s.blend.sign[k];
                }
            }
            s.prepared = nb;
        }
        float* op[kPoseLanes];
        float* on[kPoseLanes];
        for (std::size_t p = 0; p < lanes; ++p) {
            op[p] = out + (first + p) * V * 3;
            on[p] = out_normals ? out_normals + (first + p) * V * 3 : nullptr;
        }
        skin_pose_block(method, layout, block, positions, normals, B * seg / segments, B * (seg + 1) / segments, op,
                        out_normals ? on : nullptr, lanes);
    });
}

}  // namespace pyskin
