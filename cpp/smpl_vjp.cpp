// The vector-Jacobian product of SmplBody::forward (smpl.h), by hand, pose by pose. With
// gV = dL/d vertices and gJ = dL/d joints:
//   g transl  = sum_v gV_v + sum_j gJ_j
//   g v_posed = (sum_j w_vj Rw_j)^T gV_v             (Rw_j: G_j's rotation)
//   g A_j     = sum_v w_vj gV_v [v_posed_v, 1]^T     (A_j = [Rw_j | tw_j - Rw_j J_j])
//   back through A_j to Rw_j, tw_j (plus gJ_j) and the rest joints, then down the tree from
//   the leaves: G_j = G_parent [R_j | J_j - J_parent];
//   g feature = posedirs^T g v_posed -> g R_j (j >= 1); g pose_j = (dR_j / d pose_j)^T g R_j;
//   g coeffs  = dirs^T g v_posed + (J_regressor . dirs)^T g J.
// Sums over vertices are float products accumulated in double.
#include <algorithm>
#include <cstdint>
#include <cmath>
#include <cstring>
#include <vector>

#include "cpu_features.h"
#include "parallel.h"
#include "simd.h"
#include "smpl.h"

namespace pyskin {
namespace {

// dR/d r_i (i = 0, 1, 2) of R = I + a K + b K^2 (Rodrigues), each row-major 3x3.
void rodrigues_derivative(const double* r, double dR[3][9]) {
    const double t2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2], t = std::sqrt(t2);
    double a, b, da, db;  // a = sin t / t, b = (1 - cos t) / t^2; da = a'(t) / t, db = b'(t) / t
    if (t < 1e-2) {  // the series: the closed forms cancel badly near 0 (errors to 1e-11 here)
        a = 1.0 - t2 / 6.0 + t2 * t2 / 120.0;
        b = 0.5 - t2 / 24.0 + t2 * t2 / 720.0;
        da = -1.0 / 3.0 + t2 / 30.0;
        db = -1.0 / 12.0 + t2 / 180.0;
    } else {
        const double s = std::sin(t), c = std::cos(t);
        a = s / t;
        b = (1.0 - c) / t2;
        da = (t * c - s) / (t2 * t);
        db = (t * s - 2.0 * (1.0 - c)) / (t2 * t2);
    }
    const double K[9] = {0, -r[2], r[1], r[2], 0, -r[0], -r[1], r[0], 0};
    double K2[9];
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) K2[3 * i + j] = K[3 * i] * K[j] + K[3 * i + 1] * K[3 + j] + K[3 * i + 2] * K[6 + j];
    static const double E[3][9] = {{0, 0, 0, 0, 0, -1, 0, 1, 0}, {0, 0, 1, 0, 0, 0, -1, 0, 0}, {0, -1, 0, 1, 0, 0, 0, 0, 0}};
    for (int i = 0; i < 3; ++i) {
        const double* Ei = E[i];
        for (int p = 0; p < 3; ++p)
            for (int q = 0; q < 3; ++q) {
                double EK = 0, KE = 0;
                for (int m = 0; m < 3; ++m) {
                    EK += Ei[3 * p + m] * K[3 * m + q];
                    KE += K[3 * p + m] * Ei[3 * m + q];
                }
                dR[i][3 * p + q] = da * r[i] * K[3 * p + q] + a * Ei[3 * p + q] + db * r[i] * K2[3 * p + q] + b * (EK + KE);
            }
    }
}

constexpr std::size_t kMaxGroup = 8;
constexpr std::size_t kVjpBlockVertices = 128;  // as forward's blocks: their tiles stay in L2
constexpr std::size_t kShares = 16;             // fixed vertex ranges with partial sums of their own
constexpr std::size_t group_for(std::size_t lanes) { return lanes == 16 ? 8 : 4; }

struct VjpJob {
    const float* tiles;
    std::size_t stride, dirs, V;
    const float* coef[kMaxGroup];   // per pose: C + P coefficients
    const float* Rw[kMaxGroup];     // per pose: J x 9 world rotations
    const float* gV[kMaxGroup];     // per pose: (V, 3)
    double* gA[kMaxGroup];          // per pose: J x 12, this share's sums
    double* gdirs[kMaxGroup];       // per pose: C + P, this share's sums
    double* gt[kMaxGroup];          // per pose: 3, this share's sums
    float* gA_block;                // G x J x 12 floats of scratch: the block's sums of g A_j (float)
    std::size_t gA_floats;          // J x 12
    const std::uint32_t* start;
    const std::int32_t* joint;
    const float* weight;
};

// One block of tiles [c0, c1) for G poses: v_posed as forward blends it, then per vertex
// g v_posed = B^T gV (B the blended world rotation) and g A_j += w gV [v_posed, 1]^T, then
// dirs^T g v_posed over the block, each tile row read once for the G poses.
template <std::size_t W, std::size_t G>
PYSKIN_INLINE void vjp_block(const VjpJob& job, std::size_t c0, std::size_t c1) {
    typedef lanes_t<W> vec;
    constexpr std::size_t L = W;
    constexpr std::size_t kMaxChunks = kVjpBlockVertices / W;
    float gvp[G][kMaxChunks][3][L];
    std::memset(gvp, 0, sizeof gvp);
    std::memset(job.gA_block, 0, G * job.gA_floats * sizeof(float));
    for (std::size_t chunk = c0; chunk < c1; ++chunk) {
        const float* t = job.tiles + chunk * job.stride;
        vec x[G], y[G], z[G], tx, ty, tz;
        std::memcpy(&tx, t, sizeof tx);
        std::memcpy(&ty, t + L, sizeof ty);
        std::memcpy(&tz, t + 2 * L, sizeof tz);
        for (std::size_t g = 0; g < G; ++g) x[g] = tx, y[g] = ty, z[g] = tz;
        const float* d = t + 3 * L;
        for (std::size_t k = 0; k < job.dirs; ++k, d += 3 * L) {
            vec dx, dy, dz;
            std::memcpy(&dx, d, sizeof dx);
            std::memcpy(&dy, d + L, sizeof dy);
            std::memcpy(&dz, d + 2 * L, sizeof dz);
            for (std::size_t g = 0; g < G; ++g) {
                const float s = job.coef[g][k];
                x[g] += s * dx;
                y[g] += s * dy;
                z[g] += s * dz;
            }
        }
        float p[G][3][L];
        for (std::size_t g = 0; g < G; ++g) {
            std::memcpy(p[g][0], &x[g], sizeof x[g]);
            std::memcpy(p[g][1], &y[g], sizeof y[g]);
            std::memcpy(p[g][2], &z[g], sizeof z[g]);
        }
        const std::size_t v0 = chunk * L, lanes = std::min(L, job.V - v0), at = chunk - c0;
        for (std::size_t g = 0; g < G; ++g) {
            const float* __restrict Rw = job.Rw[g];
            const float* __restrict gV = job.gV[g] + 3 * v0;
            float* __restrict gA = job.gA_block + g * job.gA_floats;
            double gt0 = 0, gt1 = 0, gt2 = 0;
            for (std::size_t l = 0; l < lanes; ++l) {
                const float g0 = gV[3 * l], g1 = gV[3 * l + 1], g2 = gV[3 * l + 2];
                const float4_t q{p[g][0][l], p[g][1][l], p[g][2][l], 1.0f};
                gt0 += g0, gt1 += g1, gt2 += g2;
                float B[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
                for (std::uint32_t k = job.start[v0 + l], end = job.start[v0 + l + 1]; k < end; ++k) {
                    const float w = job.weight[k];
                    const std::size_t j = static_cast<std::size_t>(job.joint[k]);
                    const float* M = Rw + 9 * j;
                    for (int e = 0; e < 9; ++e) B[e] += w * M[e];
                    float* a = gA + 12 * j;
                    float4_t r0, r1, r2;
                    std::memcpy(&r0, a, sizeof r0);
                    std::memcpy(&r1, a + 4, sizeof r1);
                    std::memcpy(&r2, a + 8, sizeof r2);
                    r0 += (w * g0) * q;
                    r1 += (w * g1) * q;
                    r2 += (w * g2) * q;
                    std::memcpy(a, &r0, sizeof r0);
                    std::memcpy(a + 4, &r1, sizeof r1);
                    std::memcpy(a + 8, &r2, sizeof r2);
                }
                for (int c = 0; c < 3; ++c) gvp[g][at][c][l] = B[c] * g0 + B[3 + c] * g1 + B[6 + c] * g2;
            }
            job.gt[g][0] += gt0;
            job.gt[g][1] += gt1;
            job.gt[g][2] += gt2;
        }
    }
    for (std::size_t g = 0; g < G; ++g) {  // the block's float sums (128 vertices) into the share's double ones
        const float* a = job.gA_block + g * job.gA_floats;
        double* sums = job.gA[g];
        for (std::size_t e = 0; e < job.gA_floats; ++e) sums[e] += a[e];
    }
    for (std::size_t k = 0; k < job.dirs; ++k) {  // dirs^T g v_posed over the block
        vec acc[G];
        for (std::size_t g = 0; g < G; ++g) acc[g] = vec{};
        for (std::size_t chunk = c0; chunk < c1; ++chunk) {
            const float* d = job.tiles + chunk * job.stride + 3 * L * (1 + k);
            vec dx, dy, dz;
            std::memcpy(&dx, d, sizeof dx);
            std::memcpy(&dy, d + L, sizeof dy);
            std::memcpy(&dz, d + 2 * L, sizeof dz);
            for (std::size_t g = 0; g < G; ++g) {
                vec a, b, c;
                std::memcpy(&a, gvp[g][chunk - c0][0], sizeof a);
                std::memcpy(&b, gvp[g][chunk - c0][1], sizeof b);
                std::memcpy(&c, gvp[g][chunk - c0][2], sizeof c);
                acc[g] += dx * a + dy * b + dz * c;
            }
        }
        for (std::size_t g = 0; g < G; ++g) {
            float s = 0.0f;
            for (std::size_t l = 0; l < L; ++l) s += acc[g][l];
            job.gdirs[g][k] += s;
        }
    }
}

#define PYSKIN_SMPL_VJP4(W)                                 \
    case 1: return vjp_block<W, 1>(job, c0, c1);            \
    case 2: return vjp_block<W, 2>(job, c0, c1);            \
    case 3: return vjp_block<W, 3>(job, c0, c1);            \
    case 4: return vjp_block<W, 4>(job, c0, c1);

void vjp_generic(const VjpJob& job, std::size_t G, std::size_t c0, std::size_t c1) {
    switch (G) { PYSKIN_SMPL_VJP4(8) }
}

#ifdef PYSKIN_HAVE_AVX2_BUILD
PYSKIN_TARGET_AVX2 void vjp_avx2(const VjpJob& job, std::size_t G, std::size_t c0, std::size_t c1) {
    switch (G) { PYSKIN_SMPL_VJP4(8) }
}
PYSKIN_TARGET_AVX512 void vjp_avx512(const VjpJob& job, std::size_t G, std::size_t c0, std::size_t c1) {
    switch (G) {
        PYSKIN_SMPL_VJP4(16)
        case 5: return vjp_block<16, 5>(job, c0, c1);
        case 6: return vjp_block<16, 6>(job, c0, c1);
        case 7: return vjp_block<16, 7>(job, c0, c1);
        case 8: return vjp_block<16, 8>(job, c0, c1);
    }
}
#endif

}  // namespace

void SmplBody::vjp(std::size_t N, const double* coeffs, const double* pose, const double* transl,
                   const float* grad_vertices, const float* grad_joints, double* g_coeffs, double* g_pose,
                   double* g_transl, int threads) const {
    (void)transl;  // transl only shifts: its gradient needs no value of it
    if (N == 0) return;
    const std::size_t D = C_ + P_, L = lanes_, stride = 3 * L * (1 + D);
    const int workers = resolve_threads(threads);
    // Per pose: the joint chain, the coefficients (as forward) and the world rotations (float).
    std::vector<double> rest(N * 3 * J_), rot(N * 9 * J_), world(N * 12 * J_);
    std::vector<float> coef(N * D), Rw(N * 9 * J_);
    run_parallel(N, workers, [&](std::size_t n, int) {
        const double* c = coeffs + n * C_;
        double* W = world.data() + n * 12 * J_;
        double* R = rot.data() + n * 9 * J_;
        chain(c, pose + n * J_ * 3, rest.data() + n * 3 * J_, R, W);
        float* k = coef.data() + n * D;
        for (std::size_t i = 0; i < C_; ++i) k[i] = static_cast<float>(c[i]);
        for (std::size_t j = 0; j < J_; ++j) {
            for (int r = 0; r < 3; ++r)
                for (int q = 0; q < 3; ++q) Rw[(n * J_ + j) * 9 + 3 * r + q] = static_cast<float>(W[12 * j + 4 * r + q]);
            if (j > 0)
                for (int e = 0; e < 9; ++e) k[C_ + 9 * (j - 1) + e] = static_cast<float>(R[9 * j + e] - (e % 4 == 0 ? 1.0 : 0.0));
        }
    });
    // The sums over vertices, in kShares fixed ranges of vertex blocks (each with sums of its
    // own, added in order afterwards: the same bits whatever the thread count), every pose
    // group in turn per block so that the block's tiles stay in L2.
    const std::size_t block_chunks = kVjpBlockVertices / L;
    const std::size_t blocks = (chunks_ + block_chunks - 1) / block_chunks;
    const std::size_t shares = std::min(blocks, kShares);
    const std::size_t per_group = group_for(L), groups = (N + per_group - 1) / per_group;
    std::vector<double> sA(shares * N * 12 * J_, 0.0), sdirs(shares * N * D, 0.0), st(shares * N * 3, 0.0);
    run_parallel(shares, workers, [&](std::size_t share, int) {
        const std::size_t b0 = share * blocks / shares, b1 = (share + 1) * blocks / shares;
        std::vector<float> scratch(kMaxGroup * 12 * J_);
        for (std::size_t b = b0; b < b1; ++b) {
            const std::size_t c0 = b * block_chunks, c1 = std::min(chunks_, c0 + block_chunks);
            for (std::size_t group = 0; group < groups; ++group) {
                const std::size_t g0 = group * per_group, G = std::min(per_group, N - g0);
                VjpJob job{tiles_.data(), stride, D, V_, {}, {}, {}, {}, {}, {}, scratch.data(), 12 * J_,
                           influence_start_.data(), influence_joint_.data(), influence_weight_.data()};
                for (std::size_t g = 0; g < G; ++g) {
                    const std::size_t n = g0 + g;
                    job.coef[g] = coef.data() + n * D;
                    job.Rw[g] = Rw.data() + n * 9 * J_;
                    job.gV[g] = grad_vertices + n * V_ * 3;
                    job.gA[g] = sA.data() + (share * N + n) * 12 * J_;
                    job.gdirs[g] = sdirs.data() + (share * N + n) * D;
                    job.gt[g] = st.data() + (share * N + n) * 3;
                }
                PYSKIN_RUN_WIDE_BUILD(L == 16, vjp, job, G, c0, c1);
            }
        }
    });
    run_parallel(N, workers, [&](std::size_t n, int) {
        std::vector<double> gA(12 * J_, 0.0), gdirs(D, 0.0);
        double gt[3] = {0, 0, 0};
        for (std::size_t share = 0; share < shares; ++share) {
            const double* a = sA.data() + (share * N + n) * 12 * J_;
            for (std::size_t e = 0; e < 12 * J_; ++e) gA[e] += a[e];
            const double* d = sdirs.data() + (share * N + n) * D;
            for (std::size_t e = 0; e < D; ++e) gdirs[e] += d[e];
            for (int e = 0; e < 3; ++e) gt[e] += st[(share * N + n) * 3 + e];
        }
        const double* restp = rest.data() + n * 3 * J_;
        const double* rotp = rot.data() + n * 9 * J_;
        const double* worldp = world.data() + n * 12 * J_;
        // Back through A_j and the joints output, then down the tree from the leaves.
        std::vector<double> gRw(9 * J_, 0.0), gtw(3 * J_, 0.0), gRest(3 * J_, 0.0);
        for (std::size_t j = 0; j < J_; ++j) {
            const double* a = gA.data() + 12 * j;
            const double* Jj = restp + 3 * j;
            const double* W = worldp + 12 * j;
            for (int r = 0; r < 3; ++r) {
                const double ga = a[4 * r + 3];
                for (int q = 0; q < 3; ++q) gRw[9 * j + 3 * r + q] += a[4 * r + q] - ga * Jj[q];
                gtw[3 * j + r] += ga + (grad_joints ? grad_joints[(n * J_ + j) * 3 + r] : 0.0);
            }
            for (int q = 0; q < 3; ++q)  // - Rw_j^T ga_j
                gRest[3 * j + q] -= W[q] * a[3] + W[4 + q] * a[7] + W[8 + q] * a[11];
        }
        std::vector<double> gR(9 * J_, 0.0);
        for (std::size_t jj = J_; jj-- > 0;) {
            const int p = parents_[jj];
            const double* R = rotp + 9 * jj;
            const double* gW = gRw.data() + 9 * jj;
            const double* gT = gtw.data() + 3 * jj;
            double* out = gR.data() + 9 * jj;
            if (p < 0) {
                for (int e = 0; e < 9; ++e) out[e] += gW[e];
                for (int d = 0; d < 3; ++d) gRest[3 * jj + d] += gT[d];
                continue;
            }
            const double* P = worldp + 12 * p;  // Rw_p in its 3x3, tw_p in column 3
            double rel[3];
            for (int d = 0; d < 3; ++d) rel[d] = restp[3 * jj + d] - restp[3 * p + d];
            for (int r = 0; r < 3; ++r)
                for (int q = 0; q < 3; ++q) {
                    double s = 0.0, u = 0.0;
                    for (int m = 0; m < 3; ++m) {
                        s += P[4 * m + r] * gW[3 * m + q];  // (Rw_p^T gRw_j)[r, q]
                        u += gW[3 * r + m] * R[3 * q + m];  // (gRw_j R_j^T)[r, q]
                    }
                    out[3 * r + q] += s;
                    gRw[9 * p + 3 * r + q] += u + gT[r] * rel[q];
                }
            for (int d = 0; d < 3; ++d) {
                gtw[3 * p + d] += gT[d];
                const double g = P[d] * gT[0] + P[4 + d] * gT[1] + P[8 + d] * gT[2];  // (Rw_p^T gtw_j)[d]
                gRest[3 * jj + d] += g;
                gRest[3 * p + d] -= g;
            }
        }
        for (std::size_t j = 1; j < J_; ++j)
            for (int e = 0; e < 9; ++e) gR[9 * j + e] += gdirs[C_ + 9 * (j - 1) + e];
        for (std::size_t j = 0; j < J_; ++j) {
            double dR[3][9];
            rodrigues_derivative(pose + (n * J_ + j) * 3, dR);
            for (int i = 0; i < 3; ++i) {
                double s = 0.0;
                for (int e = 0; e < 9; ++e) s += dR[i][e] * gR[9 * j + e];
                g_pose[(n * J_ + j) * 3 + i] = s;
            }
        }
        for (std::size_t i = 0; i < C_; ++i) {
            double s = gdirs[i];
            for (std::size_t j = 0; j < J_; ++j)
                for (int d = 0; d < 3; ++d) s += joint_dirs_[(3 * j + d) * C_ + i] * gRest[3 * j + d];
            g_coeffs[n * C_ + i] = s;
        }
        for (int d = 0; d < 3; ++d) {
            double s = gt[d];
            if (grad_joints)
                for (std::size_t j = 0; j < J_; ++j) s += grad_joints[(n * J_ + j) * 3 + d];
            g_transl[3 * n + d] = s;
        }
    });
}

}  // namespace pyskin
