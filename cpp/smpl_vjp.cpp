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
#include <cmath>
#include <cstring>
#include <vector>

#include "parallel.h"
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

}  // namespace

void SmplBody::vjp(std::size_t N, const double* coeffs, const double* pose, const double* transl,
                   const float* grad_vertices, const float* grad_joints, double* g_coeffs, double* g_pose,
                   double* g_transl, int threads) const {
    (void)transl;  // transl only shifts: its gradient needs no value of it
    const std::size_t D = C_ + P_, L = lanes_, stride = 3 * L * (1 + D);
    run_parallel(N, resolve_threads(threads), [&](std::size_t n, int) {
        const double* c = coeffs + n * C_;
        std::vector<double> rest(3 * J_), rot(9 * J_), world(12 * J_);
        chain(c, pose + n * J_ * 3, rest.data(), rot.data(), world.data());
        std::vector<float> coef(D), Rw(9 * J_);
        for (std::size_t i = 0; i < C_; ++i) coef[i] = static_cast<float>(c[i]);
        for (std::size_t j = 0; j < J_; ++j) {
            for (int r = 0; r < 3; ++r)
                for (int q = 0; q < 3; ++q) Rw[9 * j + 3 * r + q] = static_cast<float>(world[12 * j + 4 * r + q]);
            if (j > 0)
                for (int e = 0; e < 9; ++e)
                    coef[C_ + 9 * (j - 1) + e] = static_cast<float>(rot[9 * j + e] - (e % 4 == 0 ? 1.0 : 0.0));
        }
        const float* gV = grad_vertices + n * V_ * 3;
        std::vector<double> gA(12 * J_, 0.0), gdirs(D, 0.0);
        double gt[3] = {0, 0, 0};
        std::vector<float> vp(3 * L), gvp(3 * L);
        for (std::size_t chunk = 0; chunk < chunks_; ++chunk) {
            const float* t = tiles_.data() + chunk * stride;
            // v_posed of the chunk's lanes (rows x, y, z), as forward blends it
            std::memcpy(vp.data(), t, 3 * L * sizeof(float));
            for (std::size_t k = 0; k < D; ++k) {
                const float s = coef[k];
                const float* d = t + 3 * L * (1 + k);
                for (std::size_t e = 0; e < 3 * L; ++e) vp[e] += s * d[e];
            }
            std::fill(gvp.begin(), gvp.end(), 0.0f);
            const std::size_t v0 = chunk * L, lanes = std::min(L, V_ - v0);
            for (std::size_t l = 0; l < lanes; ++l) {
                const std::size_t v = v0 + l;
                const float g[3] = {gV[3 * v], gV[3 * v + 1], gV[3 * v + 2]};
                const float p[4] = {vp[l], vp[L + l], vp[2 * L + l], 1.0f};
                for (int d = 0; d < 3; ++d) gt[d] += g[d];
                float B[9] = {0};
                for (std::uint32_t k = influence_start_[v]; k < influence_start_[v + 1]; ++k) {
                    const float w = influence_weight_[k];
                    const std::size_t j = static_cast<std::size_t>(influence_joint_[k]);
                    const float* M = Rw.data() + 9 * j;
                    for (int e = 0; e < 9; ++e) B[e] += w * M[e];
                    double* a = gA.data() + 12 * j;
                    for (int r = 0; r < 3; ++r) {
                        const double wg = static_cast<double>(w * g[r]);
                        for (int q = 0; q < 4; ++q) a[4 * r + q] += wg * p[q];
                    }
                }
                for (int q = 0; q < 3; ++q) gvp[q * L + l] = B[q] * g[0] + B[3 + q] * g[1] + B[6 + q] * g[2];
            }
            for (std::size_t k = 0; k < D; ++k) {  // dirs^T g v_posed over this chunk
                const float* d = t + 3 * L * (1 + k);
                float s = 0.0f;
                for (std::size_t e = 0; e < 3 * L; ++e) s += d[e] * gvp[e];
                gdirs[k] += s;
            }
        }
        // Back through A_j and the joints output, then down the tree from the leaves.
        std::vector<double> gRw(9 * J_, 0.0), gtw(3 * J_, 0.0), gRest(3 * J_, 0.0);
        for (std::size_t j = 0; j < J_; ++j) {
            const double* a = gA.data() + 12 * j;
            const double* Jj = rest.data() + 3 * j;
            const double* W = world.data() + 12 * j;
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
            const double* R = rot.data() + 9 * jj;
            const double* gW = gRw.data() + 9 * jj;
            const double* gT = gtw.data() + 3 * jj;
            double* out = gR.data() + 9 * jj;
            if (p < 0) {
                for (int e = 0; e < 9; ++e) out[e] += gW[e];
                for (int d = 0; d < 3; ++d) gRest[3 * jj + d] += gT[d];
                continue;
            }
            const double* P = world.data() + 12 * p;  // Rw_p in its 3x3, tw_p in column 3
            double rel[3];
            for (int d = 0; d < 3; ++d) rel[d] = rest[3 * jj + d] - rest[3 * p + d];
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
