// SMPL-family forward pass (smpl.h). The blend shapes are the cost: 3 (C + P) multiply-adds
// per vertex (P = 207 for SMPL) against about 12 per influence for the skinning. They run on
// tiles of eight vertices whose directions lie side by side (x, y, z rows of eight floats), a
// few poses at a time so that each tile is read once per group of poses.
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

constexpr std::size_t L = SmplBody::kLanes;
constexpr std::size_t kGroup = 4;          // poses blended together per tile read
constexpr std::size_t kBlockChunks = 16;   // chunks (of eight vertices) per work item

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

template <std::size_t G>
PYSKIN_INLINE void blend_block(const BlockJob& job, std::size_t c0, std::size_t c1) {
    for (std::size_t chunk = c0; chunk < c1; ++chunk) {
        const float* t = job.tiles + chunk * job.stride;
        float8_t x[G], y[G], z[G];
        float8_t tx, ty, tz;
        std::memcpy(&tx, t, sizeof tx);
        std::memcpy(&ty, t + L, sizeof ty);
        std::memcpy(&tz, t + 2 * L, sizeof tz);
        for (std::size_t g = 0; g < G; ++g) x[g] = tx, y[g] = ty, z[g] = tz;
        const float* d = t + 3 * L;
        for (std::size_t c = 0; c < job.dirs; ++c, d += 3 * L) {
            float8_t dx, dy, dz;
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
        for (std::size_t g = 0; g < G; ++g) {
            const float* mats = job.mats[g];
            float* out = job.out[g];
            for (std::size_t l = 0; l < lanes; ++l) {
                const std::size_t v = v0 + l;
                float A[12] = {0};
                for (std::uint32_t k = job.start[v]; k < job.start[v + 1]; ++k) {
                    const float w = job.weight[k];
                    const float* M = mats + 12 * static_cast<std::size_t>(job.joint[k]);
                    for (int e = 0; e < 12; ++e) A[e] += w * M[e];
                }
                const float px = x[g][l], py = y[g][l], pz = z[g][l];
                float* o = out + 3 * v;
                o[0] = A[0] * px + A[1] * py + A[2] * pz + A[3];
                o[1] = A[4] * px + A[5] * py + A[6] * pz + A[7];
                o[2] = A[8] * px + A[9] * py + A[10] * pz + A[11];
            }
        }
    }
}

void blend_generic(const BlockJob& job, std::size_t G, std::size_t c0, std::size_t c1) {
    switch (G) {
        case 1: return blend_block<1>(job, c0, c1);
        case 2: return blend_block<2>(job, c0, c1);
        case 3: return blend_block<3>(job, c0, c1);
        default: return blend_block<4>(job, c0, c1);
    }
}

#ifdef PYSKIN_HAVE_AVX2_BUILD
PYSKIN_TARGET_AVX2 void blend_avx2(const BlockJob& job, std::size_t G, std::size_t c0, std::size_t c1) {
    switch (G) {
        case 1: return blend_block<1>(job, c0, c1);
        case 2: return blend_block<2>(job, c0, c1);
        case 3: return blend_block<3>(job, c0, c1);
        default: return blend_block<4>(job, c0, c1);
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
    : V_(V), J_(J), C_(C), P_(J > 0 ? 9 * (J - 1) : 0), chunks_((V + L - 1) / L) {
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

void SmplBody::forward(std::size_t N, const double* coeffs, const double* pose, const double* transl,
                       float* vertices, float* joints, int threads) const {
    if (N == 0) return;
    const std::size_t D = C_ + P_;
    const int workers = resolve_threads(threads);
    std::vector<float> coef(N * D), mats(N * J_ * 12);
    // Per pose: the coefficients (betas, expression, pose feature), the shaped rest joints, the
    // world transforms G_j and the skinning matrices A_j (double, then float).
    run_parallel(N, workers, [&](std::size_t n, int) {
        const double* c = coeffs + n * C_;
        float* k = coef.data() + n * D;
        for (std::size_t i = 0; i < C_; ++i) k[i] = static_cast<float>(c[i]);
        std::vector<double> rest(3 * J_), world(12 * J_);
        for (std::size_t j = 0; j < J_; ++j)
            for (std::size_t d = 0; d < 3; ++d) {
                double s = joint_template_[3 * j + d];
                const double* jd = joint_dirs_.data() + (3 * j + d) * C_;
                for (std::size_t i = 0; i < C_; ++i) s += jd[i] * c[i];
                rest[3 * j + d] = s;
            }
        const double* t = transl + 3 * n;
        for (std::size_t j = 0; j < J_; ++j) {
            double R[9];
            rodrigues(pose + (n * J_ + j) * 3, R);
            if (j > 0)
                for (int e = 0; e < 9; ++e) k[C_ + 9 * (j - 1) + e] = static_cast<float>(R[e] - (e % 4 == 0 ? 1.0 : 0.0));
            double* G = world.data() + 12 * j;
            const int p = parents_[j];
            double rel[3];
            for (int d = 0; d < 3; ++d) rel[d] = rest[3 * j + d] - (p >= 0 ? rest[3 * p + d] : 0.0);
            if (p < 0) {
                for (int r = 0; r < 3; ++r) {
                    for (int q = 0; q < 3; ++q) G[4 * r + q] = R[3 * r + q];
                    G[4 * r + 3] = rel[r];
                }
            } else {
                const double* P = world.data() + 12 * p;
                for (int r = 0; r < 3; ++r) {
                    for (int q = 0; q < 3; ++q)
                        G[4 * r + q] = P[4 * r] * R[q] + P[4 * r + 1] * R[3 + q] + P[4 * r + 2] * R[6 + q];
                    G[4 * r + 3] = P[4 * r] * rel[0] + P[4 * r + 1] * rel[1] + P[4 * r + 2] * rel[2] + P[4 * r + 3];
                }
            }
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
    // (kBlockChunks x 24 (1 + C + P) floats, 330 KB for SMPL) stay in the core's L2 while all
    // the poses are blended, so a batch reads the 17 MB of SMPL's blend shapes from memory once.
    const std::size_t groups = (N + kGroup - 1) / kGroup;
    const std::size_t blocks = (chunks_ + kBlockChunks - 1) / kBlockChunks;
    run_parallel(blocks, workers, [&](std::size_t b, int) {
        const std::size_t c0 = b * kBlockChunks, c1 = std::min(chunks_, c0 + kBlockChunks);
        for (std::size_t group = 0; group < groups; ++group) {
            const std::size_t g0 = group * kGroup, G = std::min(kGroup, N - g0);
            BlockJob job{tiles_.data(), 3 * L * (1 + D), D, V_, {}, {}, {}, influence_start_.data(),
                         influence_joint_.data(), influence_weight_.data()};
            for (std::size_t g = 0; g < G; ++g) {
                job.coef[g] = coef.data() + (g0 + g) * D;
                job.mats[g] = mats.data() + (g0 + g) * J_ * 12;
                job.out[g] = vertices + (g0 + g) * V_ * 3;
            }
            PYSKIN_RUN_BUILD(blend, job, G, c0, c1);
        }
    });
}

}  // namespace pyskin
