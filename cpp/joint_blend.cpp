#include "joint_blend.h"

#include <glm/gtc/quaternion.hpp>

namespace pyskin {

void prepare_blend(Method method, const std::vector<glm::mat4>& M, JointBlend& out) {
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
    for (std::size_t j = 0; j < J; ++j) {
        const glm::quat q = glm::normalize(glm::quat_cast(glm::mat3(M[j])));
        const glm::vec3 t(M[j][3]);
        // qe = 0.5 * (0, t) * q0
        const float ew = -0.5f * glm::dot(t, glm::vec3(q.x, q.y, q.z));
        const glm::vec3 ev = 0.5f * (q.w * t + glm::cross(t, glm::vec3(q.x, q.y, q.z)));
        float* d = &out.dual_quaternions[j * 8];
        d[0] = q.w; d[1] = q.x; d[2] = q.y; d[3] = q.z;
        d[4] = ew;  d[5] = ev.x; d[6] = ev.y; d[7] = ev.z;
    }
    // The sign flip towards a vertex's pivot depends only on the pair of joints.
    out.flip_signs.resize(J * J);
    for (std::size_t i = 0; i < J; ++i)
        for (std::size_t j = 0; j < J; ++j) {
            const float* a = &out.dual_quaternions[i * 8];
            const float* b = &out.dual_quaternions[j * 8];
            out.flip_signs[i * J + j] = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3] < 0.0f ? -1.0f : 1.0f;
        }
}

void PoseBlock::resize(Method method, std::size_t J) {
    matrix_rows.resize(method == Method::LBS ? J * 12 : 0);
    dual_quaternions.resize(method == Method::DQS ? J * 8 : 0);
    flip_signs.resize(method == Method::DQS ? J * J : 0);
}

void PoseBlock::set_lane(Method method, std::size_t p, const JointBlend& blend) {
    if (method == Method::LBS) {
        const std::size_t J = blend.matrix_columns.size() / 16;
        for (std::size_t j = 0; j < J; ++j)
            for (std::size_t r = 0; r < 3; ++r)
                for (std::size_t c = 0; c < 4; ++c)
                    matrix_rows[j * 12 + 4 * r + c].v[p] = blend.matrix_columns[j * 16 + 4 * c + r];
        return;
    }
    for (std::size_t k = 0; k < blend.dual_quaternions.size(); ++k) dual_quaternions[k].v[p] = blend.dual_quaternions[k];
    for (std::size_t k = 0; k < blend.flip_signs.size(); ++k) flip_signs[k].v[p] = blend.flip_signs[k];
}

}  // namespace pyskin
