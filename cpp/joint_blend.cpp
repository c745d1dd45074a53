#include "joint_blend.h"

#include <algorithm>
#include <cmath>

#include <glm/gtc/quaternion.hpp>
#include <glm/mat3x3.hpp>

namespace pyskin {

bool is_rigid(const std::vector<glm::mat4>& M) {
    for (const glm::mat4& m : M) {
        const glm::mat3 a(m);
        const glm::mat3 e = glm::transpose(a) * a;
        for (int c = 0; c < 3; ++c)
            for (int r = 0; r < 3; ++r)
                if (!(std::abs(e[c][r] - (c == r ? 1.0f : 0.0f)) <= kRigidTolerance)) return false;
    }
    return true;
}

namespace {

// The rotation Q of A = Q S (polar decomposition, det A > 0), by Newton's iteration
// X <- (g X + X^-T / g) / 2 with Frobenius-norm scaling g, in double.
glm::dmat3 polar_rotation(const glm::dmat3& A) {
    auto frobenius = [](const glm::dmat3& m) {
        double s = 0.0;
        for (int c = 0; c < 3; ++c) s += glm::dot(m[c], m[c]);
        return std::sqrt(s);
    };
    glm::dmat3 X = A;
    for (int it = 0; it < 64; ++it) {
        const glm::dmat3 Xit = glm::transpose(glm::inverse(X));
        const double g = std::sqrt(frobenius(Xit) / frobenius(X));
        const glm::dmat3 Y = 0.5 * (g * X + (1.0 / g) * Xit);
        double change = 0.0;
        for (int c = 0; c < 3; ++c)
            for (int r = 0; r < 3; ++r) change = std::max(change, std::abs(Y[c][r] - X[c][r]));
        X = Y;
        if (change <= 1e-14) break;
    }
    return X;
}

// The dual quaternion (q0, qe) of rotation r and translation t into d[0..7].
void dual_quaternion(const glm::mat3& r, const glm::vec3& t, float* d) {
    const glm::quat q = glm::normalize(glm::quat_cast(r));
    // qe = 0.5 * (0, t) * q0
    const float ew = -0.5f * glm::dot(t, glm::vec3(q.x, q.y, q.z));
    const glm::vec3 ev = 0.5f * (q.w * t + glm::cross(t, glm::vec3(q.x, q.y, q.z)));
    d[0] = q.w; d[1] = q.x; d[2] = q.y; d[3] = q.z;
    d[4] = ew;  d[5] = ev.x; d[6] = ev.y; d[7] = ev.z;
}

}  // namespace

void prepare_blend(Method method, const std::vector<glm::mat4>& M, JointBlend& out, bool with_lanes) {
    const std::size_t J = M.size();
    if (method == Method::LBS) {
        out.matrix_columns.resize(J * 16);
        for (std::size_t j = 0; j < J; ++j)
            for (int c = 0; c < 4; ++c) {
                for (int r = 0; r < 3; ++r) out.matrix_columns[j * 16 + c * 4 + r] = M[j][c][r];  // glm is m[col][row]
                out.matrix_columns[j * 16 + c * 4 + 3] = 0.0f;
            }
        return;
    }
    out.dual_quaternions.resize(J * 8);
    out.stretched_lanes.reset();
    if (is_rigid(M)) {
        out.stretch.clear();
        for (std::size_t j = 0; j < J; ++j) dual_quaternion(glm::mat3(M[j]), glm::vec3(M[j][3]), &out.dual_quaternions[j * 8]);
    } else {
        out.stretch.resize(J * 9);
        for (std::size_t j = 0; j < J; ++j) {
            const glm::dmat3 A = glm::dmat3(glm::mat3(M[j]));  // not A(glm::mat3(M[j])): clang reads that as a function
            const glm::dmat3 Q = polar_rotation(A);
            const glm::dmat3 S = glm::transpose(Q) * A;
            dual_quaternion(glm::mat3(Q), glm::vec3(M[j][3]), &out.dual_quaternions[j * 8]);
            for (int r = 0; r < 3; ++r)
                for (int c = 0; c < 3; ++c)  // symmetric up to round-off: keep it exactly so
                    out.stretch[j * 9 + 3 * r + c] = static_cast<float>(0.5 * (S[c][r] + S[r][c]));
        }
    }
    // The sign flip towards a vertex's pivot depends only on the pair of joints.
    out.flip_signs.resize(J * J);
    for (std::size_t i = 0; i < J; ++i)
        for (std::size_t j = 0; j < J; ++j) {
            const float* a = &out.dual_quaternions[i * 8];
            const float* b = &out.dual_quaternions[j * 8];
            out.flip_signs[i * J + j] = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3] < 0.0f ? -1.0f : 1.0f;
        }
    if (!out.stretch.empty() && with_lanes) {
        auto lanes = std::make_shared<PoseBlock>();
        lanes->resize(method, J, kPoseLanes);
        for (std::size_t p = 0; p < kPoseLanes; ++p) lanes->set_lane(method, p, out);
        out.stretched_lanes = std::move(lanes);
    }
}

void PoseBlock::resize(Method method, std::size_t J, std::size_t lanes) {
    width = lanes;
    matrix_rows.resize(method == Method::LBS ? J * 12 * width : 0);
    dual_quaternions.resize(method == Method::DQS ? J * 8 * width : 0);
    flip_signs.resize(method == Method::DQS ? J * J * width : 0);
    stretch.resize(method == Method::DQS ? J * 9 * width : 0);
}

void PoseBlock::set_lane(Method method, std::size_t p, const JointBlend& blend) {
    const std::size_t W = width;
    if (method == Method::LBS) {
        const std::size_t J = blend.matrix_columns.size() / 16;
        float* rows = matrix_rows.data();
        for (std::size_t j = 0; j < J; ++j)
            for (std::size_t r = 0; r < 3; ++r)
                for (std::size_t c = 0; c < 4; ++c)
                    rows[(j * 12 + 4 * r + c) * W + p] = blend.matrix_columns[j * 16 + 4 * c + r];
        return;
    }
    for (std::size_t k = 0; k < blend.dual_quaternions.size(); ++k)
        dual_quaternions.data()[k * W + p] = blend.dual_quaternions[k];
    for (std::size_t k = 0; k < blend.flip_signs.size(); ++k) flip_signs.data()[k * W + p] = blend.flip_signs[k];
    for (std::size_t k = 0; k < blend.stretch.size(); ++k) stretch.data()[k * W + p] = blend.stretch[k];
}

}  // namespace pyskin
