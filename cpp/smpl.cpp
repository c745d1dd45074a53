// SMPL-family forward pass (smpl.h). The blend shapes are the cost: 3 (C + P) multiply-adds
// per vertex (P = 207 for SMPL) against about 12 per influence for the skinning. They run on
// tiles of a register's width of vertices (8; 16 where the AVX-512 build runs) whose directions
// lie side by side (x, y, z rows), four poses at a time so that each tile is read once per
// group of poses.
#include "smpl.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "cpu_features.h"
#include "parallel.h"
#include "simd.h"

namespace pyskin {
namespace {

// Poses blended together per tile read: 4 in the 8-lane builds (12 accumulators of their 16
// registers), 8 in the AVX-512 one (24 of its 32). More poses per read matter because the
// tiles come from L2: 12 multiply-adds per three loads of a tile row run out of L2 bandwidth.
constexpr std::size_t kGroup = 8;
constexpr std::size_t group_for(std::size_t lanes) { return lanes == 16 ? 8 : 4; }
constexpr std::size_t kBlockVertices = 128;     // vertices per work item (16 chunks of 8, 8 of 16)

struct BlockJob {
    const float* tiles;
    std::size_t stride;                 // floats per chunk
    std::size_t dirs;                   // C + P
    std::size_t V;
    const float* coef[kGroup];          // per pose: C + P coefficients
    const float* mats[kGroup];          // per pose: J x 12 (3 x 4 row-major)
    float* out[kGroup];                 // per pose: (V, 3)
    const std::uint32_t* start;
    const std::int32_t* joint;
    const float* weight;
};

// W lanes (vertices) per tile: 8 in the portable and AVX2 builds, 16 in the AVX-512 one.
template <std::size_t W, std::size_t G>
PYSKIN_INLINE void blend_block(const BlockJob& job, std::size_t c0, std::size_t c1) {
    constexpr std::size_t L = W;
    typedef lanes_t<W> vec;
    for (std::size_t chunk = c0; chunk < c1; ++chunk) {
        const float* t = job.tiles + chunk * job.stride;
        vec x[G], y[G], z[G];
        vec tx, ty, tz;
        std::memcpy(&tx, t, sizeof tx);
        std::memcpy(&ty, t + L, sizeof ty);
        std::memcpy(&tz, t + 2 * L, sizeof tz);
        for (std::size_t g = 0; g < G; ++g) x[g] = tx, y[g] = ty, z[g] = tz;
        const float* d = t + 3 * L;
        for (std::size_t c = 0; c < job.dirs; ++c, d += 3 * L) {
            vec dx, dy, dz;
            std::memcpy(&dx, d, sizeof dx);
            std::memcpy(&dy, d + L, sizeof dy);
            std::memcpy(&dz, d + 2 * L, sizeof dz);
            for (std::size_t g = 0; g < G; ++g) {
                const float s = job.coef[g][c];
                x[g] += s * dx;
                y[g] += s * dy;
                z[g] += s * dz;
            }
        }
        const std::size_t v0 = chunk * L;
        const std::size_t lanes = std::min(L, job.V - v0);
        // The skinning, vertex by vertex: each influence adds w M_j as three rows of four
        // floats; the posed vertex (x, y, z, 1) then meets each row. The lanes go through
        // memory once (an indexed vector element is a store and a load each time).
        float p[G][3][L];
        for (std::size_t g = 0; g < G; ++g) {
            std::memcpy(p[g][0], &x[g], sizeof x[g]);
            std::memcpy(p[g][1], &y[g], sizeof y[g]);
            std::memcpy(p[g][2], &z[g], sizeof z[g]);
        }
        const std::uint32_t* __restrict start = job.start;
        const std::int32_t* __restrict joint = job.joint;
        const float* __restrict weight = job.weight;
        for (std::size_t g = 0; g < G; ++g) {
            const float* __restrict mats = job.mats[g];
            float* __restrict out = job.out[g] + 3 * v0;
            for (std::size_t l = 0; l < lanes; ++l) {
                float4_t r0{0, 0, 0, 0}, r1{0, 0, 0, 0}, r2{0, 0, 0, 0};
                for (std::uint32_t k = start[v0 + l], end = start[v0 + l + 1]; k < end; ++k) {
                    const float w = weight[k];
                    const float* M = mats + 12 * static_cast<std::size_t>(joint[k]);
                    float4_t m0, m1, m2;
                    std::memcpy(&m0, M, sizeof m0);
                    std::memcpy(&m1, M + 4, sizeof m1);
                    std::memcpy(&m2, M + 8, sizeof m2);
                    r0 += w * m0;
                    r1 += w * m1;
                    r2 += w * m2;
                }
                const float4_t q{p[g][0][l], p[g][1][l], p[g][2][l], 1.0f};
                const float4_t a = r0 * q, b = r1 * q, c = r2 * q;
                out[3 * l] = (a[0] + a[1]) + (a[2] + a[3]);
                out[3 * l + 1] = (b[0] + b[1]) + (b[2] + b[3]);
                out[3 * l + 2] = (c[0] + c[1]) + (c[2] + c[3]);
            }
        }
    }
}

#define PYSKIN_SMPL_BLEND4(W)                                     \
    case 1: return blend_block<W, 1>(job, c0, c1);                \
    case 2: return blend_block<W, 2>(job, c0, c1);                \
    case 3: return blend_block<W, 3>(job, c0, c1);                \
    case 4: return blend_block<W, 4>(job, c0, c1);

void blend_generic(const BlockJob& job, std::size_t G, std::size_t c0, std::size_t c1) {
    switch (G) { PYSKIN_SMPL_BLEND4(8) }
}

#ifdef PYSKIN_HAVE_AVX2_BUILD
PYSKIN_TARGET_AVX2 void blend_avx2(const BlockJob& job, std::size_t G, std::size_t c0, std::size_t c1) {
    switch (G) { PYSKIN_SMPL_BLEND4(8) }
}
PYSKIN_TARGET_AVX512 void blend_avx512(const BlockJob& job, std::size_t G, std::size_t c0, std::size_t c1) {
    switch (G) {
        PYSKIN_SMPL_BLEND4(16)
        case 5: return blend_block<16, 5>(job, c0, c1);
        case 6: return blend_block<16, 6>(job, c0, c1);
        case 7: return blend_block<16, 7>(job, c0, c1);
        case 8: return blend_block<16, 8>(job, c0, c1);
    }
}
#endif

// Axis-angle to a row-major 3x3 (Rodrigues), exact near zero by its series.
void rodrigues(const double* r, double* R) {
    const double t2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
    const double t = std::sqrt(t2);
    const double a = t < 1e-6 ? 1.0 - t2 / 6.0 : std::sin(t) / t;
    const double b = t < 1e-6 ? 0.5 - t2 / 24.0 : (1.0 - std::cos(t)) / t2;
    const double x = r[0], y = r[1], z = r[2];
    // I + a K + b K^2, K = [[0, -z, y], [z, 0, -x], [-y, x, 0]]
    R[0] = 1.0 - b * (y * y + z * z);
    R[1] = -a * z + b * x * y;
    R[2] = a * y + b * x * z;
    R[3] = a * z + b * x * y;
    R[4] = 1.0 - b * (x * x + z * z);
    R[5] = -a * x + b * y * z;
    R[6] = -a * y + b * x * z;
    R[7] = a * x + b * y * z;
    R[8] = 1.0 - b * (x * x + y * y);
}

}  // namespace

SmplBody::SmplBody(std::size_t V, std::size_t J, std::size_t C, const double* v_template, const double* dirs,
                   const double* posedirs, const double* regressor, const std::int64_t* parents,
                   const double* weights)
    : V_(V), J_(J), C_(C), P_(J > 0 ? 9 * (J - 1) : 0), lanes_(widest_lanes()), chunks_((V + lanes_ - 1) / lanes_) {
    const std::size_t L = lanes_;
    if (J == 0 || V == 0) throw std::invalid_argument("a body needs vertices and joints");
    parents_.resize(J);
    for (std::size_t j = 0; j < J; ++j) {
        if (j == 0 ? parents[j] != -1 : (parents[j] < 0 || static_cast<std::size_t>(parents[j]) >= j))
            throw std::invalid_argument("parents must come before their children, parents[0] = -1");
        parents_[j] = static_cast<std::int32_t>(parents[j]);
    }
    const std::size_t D = C_ + P_;
    const std::size_t stride = 3 * L * (1 + D);
    tiles_.assign(chunks_ * stride, 0.0f);  // lanes past V stay zero
    for (std::size_t v = 0; v < V; ++v) {
        float* t = tiles_.data() + (v / L) * stride + v % L;
        for (std::size_t d = 0; d < 3; ++d) {
            t[d * L] = static_cast<float>(v_template[3 * v + d]);
            for (std::size_t c = 0; c < C_; ++c) t[3 * L * (1 + c) + d * L] = static_cast<float>(dirs[(3 * v + d) * C_ + c]);
            for (std::size_t p = 0; p < P_; ++p)
                t[3 * L * (1 + C_ + p) + d * L] = static_cast<float>(posedirs[(3 * v + d) * P_ + p]);
        }
    }
    joint_template_.assign(3 * J, 0.0);
    joint_dirs_.assign(3 * J * C_, 0.0);
    for (std::size_t j = 0; j < J; ++j)
        for (std::size_t v = 0; v < V; ++v) {
            const double r = regressor[j * V + v];
            if (r == 0.0) continue;  // the official regressors are sparse
            for (std::size_t d = 0; d < 3; ++d) {
                joint_template_[3 * j + d] += r * v_template[3 * v + d];
                for (std::size_t c = 0; c < C_; ++c) joint_dirs_[(3 * j + d) * C_ + c] += r * dirs[(3 * v + d) * C_ + c];
            }
        }
    influence_start_.assign(V + 1, 0);
    for (std::size_t v = 0; v < V; ++v) {
        for (std::size_t j = 0; j < J; ++j) {
            const double w = weights[v * J + j];
            if (w == 0.0) continue;
            influence_joint_.push_back(static_cast<std::int32_t>(j));
            influence_weight_.push_back(static_cast<float>(w));
        }
        influence_start_[v + 1] = static_cast<std::uint32_t>(influence_joint_.size());
    }
}

void SmplBody::chain(const double* c, const double* pose, double* rest, double* rot, double* world) const {
    for (std::size_t j = 0; j < J_; ++j)
        for (std::size_t d = 0; d < 3; ++d) {
            double s = joint_template_[3 * j + d];
            const double* jd = joint_dirs_.data() + (3 * j + d) * C_;
            for (std::size_t i = 0; i < C_; ++i) s += jd[i] * c[i];
            rest[3 * j + d] = s;
        }
    for (std::size_t j = 0; j < J_; ++j) {
        double* R = rot + 9 * j;
        rodrigues(pose + 3 * j, R);
        double* G = world + 12 * j;
        const int p = parents_[j];
        double rel[3];
        for (int d = 0; d < 3; ++d) rel[d] = rest[3 * j + d] - (p >= 0 ? rest[3 * p + d] : 0.0);
        if (p < 0) {
            for (int r = 0; r < 3; ++r) {
                for (int q = 0; q < 3; ++q) G[4 * r + q] = R[3 * r + q];
                G[4 * r + 3] = rel[r];
            }
        } else {
            const double* P = world + 12 * p;
            for (int r = 0; r < 3; ++r) {
                for (int q = 0; q < 3; ++q)
                    G[4 * r + q] = P[4 * r] * R[q] + P[4 * r + 1] * R[3 + q] + P[4 * r + 2] * R[6 + q];
                G[4 * r + 3] = P[4 * r] * rel[0] + P[4 * r + 1] * rel[1] + P[4 * r + 2] * rel[2] + P[4 * r + 3];
            }
        }
    }
}

void SmplBody::forward(std::size_t N, const double* coeffs, const double* pose, const double* transl,
                       float* vertices, float* joints, int threads) const {
    if (N == 0) return;
    const std::size_t D = C_ + P_, L = lanes_;
    const int workers = resolve_threads(threads);
    std::vector<float> coef(N * D), mats(N * J_ * 12);
    // Per pose: the coefficients (betas, expression, pose feature), the shaped rest joints, the
    // world transforms G_j and the skinning matrices A_j (double, then float).
    run_parallel(N, workers, [&](std::size_t n, int) {
        const double* c = coeffs + n * C_;
        float* k = coef.data() + n * D;
        for (std::size_t i = 0; i < C_; ++i) k[i] = static_cast<float>(c[i]);
        std::vector<double> rest(3 * J_), rot(9 * J_), world(12 * J_);
        chain(c, pose + n * J_ * 3, rest.data(), rot.data(), world.data());
        const double* t = transl + 3 * n;
        for (std::size_t j = 0; j < J_; ++j) {
            const double* R = rot.data() + 9 * j;
            if (j > 0)
                for (int e = 0; e < 9; ++e) k[C_ + 9 * (j - 1) + e] = static_cast<float>(R[e] - (e % 4 == 0 ? 1.0 : 0.0));
            const double* G = world.data() + 12 * j;
            float* M = mats.data() + (n * J_ + j) * 12;
            float* out_joint = joints + (n * J_ + j) * 3;
            for (int r = 0; r < 3; ++r) {
                const double* g = G + 4 * r;
                for (int q = 0; q < 3; ++q) M[4 * r + q] = static_cast<float>(g[q]);
                M[4 * r + 3] = static_cast<float>(g[3] - (g[0] * rest[3 * j] + g[1] * rest[3 * j + 1] + g[2] * rest[3 * j + 2]) + t[r]);
                out_joint[r] = static_cast<float>(g[3] + t[r]);
            }
        }
    });
    // Work items are vertex blocks, each taking every pose group in turn: a block's tiles
    // (kBlockVertices x 3 (1 + C + P) floats, 330 KB for SMPL) stay in the core's L2 while all
    // the poses are blended, so a batch reads the 17 MB of SMPL's blend shapes from memory once.
    const std::size_t per_group = group_for(L), groups = (N + per_group - 1) / per_group;
    const std::size_t block_chunks = kBlockVertices / L;
    const std::size_t blocks = (chunks_ + block_chunks - 1) / block_chunks;
    run_parallel(blocks, workers, [&](std::size_t b, int) {
        const std::size_t c0 = b * block_chunks, c1 = std::min(chunks_, c0 + block_chunks);
        for (std::size_t group = 0; group < groups; ++group) {
            const std::size_t g0 = group * per_group, G = std::min(per_group, N - g0);
            BlockJob job{tiles_.data(), 3 * L * (1 + D), D, V_, {}, {}, {}, influence_start_.data(),
                         influence_joint_.data(), influence_weight_.data()};
            for (std::size_t g = 0; g < G; ++g) {
                job.coef[g] = coef.data() + (g0 + g) * D;
                job.mats[g] = mats.data() + (g0 + g) * J_ * 12;
                job.out[g] = vertices + (g0 + g) * V_ * 3;
            }
            PYSKIN_RUN_WIDE_BUILD(L == 16, blend, job, G, c0, c1);
        }
    });
}

}  // namespace pyskin
