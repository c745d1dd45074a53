#include "skinning.h"

#include <cmath>
#include <cstring>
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

// Four floats in one SIMD register (SSE on x86-64, NEON on arm64): GCC/Clang vector extension.
typedef float f4 __attribute__((vector_size(16)));

inline f4 load4(const float* p) {
    f4 v;
    std::memcpy(&v, p, sizeof v);
    return v;
}

void lbs_range(const Weights& w, const float* affine, const float* P, const float* N, std::size_t begin,
               std::size_t end, float* outP, float* outN) {
    const std::uint32_t* off = w.offsets.data();
    const std::int32_t* jt = w.joints.data();
    const float* wt = w.weights.data();
    for (std::size_t i = begin; i < end; ++i) {
        // A = sum_k w_k M_k, kept as its 4 columns (x, y, z, 0).
        f4 c0 = {0, 0, 0, 0}, c1 = c0, c2 = c0, c3 = c0;
        for (std::uint32_t k = off[i]; k < off[i + 1]; ++k) {
            const float* m = affine + 16 * static_cast<std::size_t>(jt[k]);
            const float s = wt[k];
            c0 += s * load4(m);
            c1 += s * load4(m + 4);
            c2 += s * load4(m + 8);
            c3 += s * load4(m + 12);
        }
        const f4 p = c0 * P[3 * i] + c1 * P[3 * i + 1] + c2 * P[3 * i + 2] + c3;
        outP[3 * i + 0] = p[0];
        outP[3 * i + 1] = p[1];
        outP[3 * i + 2] = p[2];
        if (outN) {
            // cof(A3) n = n.x * (a1 x a2) + n.y * (a2 x a0) + n.z * (a0 x a1), a_k the columns.
            const glm::vec3 a0(c0[0], c0[1], c0[2]), a1(c1[0], c1[1], c1[2]), a2(c2[0], c2[1], c2[2]);
            const glm::vec3 n = N[3 * i] * glm::cross(a1, a2) + N[3 * i + 1] * glm::cross(a2, a0) +
                                N[3 * i + 2] * glm::cross(a0, a1);
            float* o = outN + 3 * i;
            o[0] = n.x; o[1] = n.y; o[2] = n.z;
            normalize3(o);
        }
    }
}

void dqs_range(const Weights& w, const float* dual, const float* P, const float* N, std::size_t begin,
               std::size_t end, float* outP, float* outN) {
    const std::uint32_t* off = w.offsets.data();
    const std::int32_t* jt = w.joints.data();
    const float* wt = w.weights.data();
    for (std::size_t i = begin; i < end; ++i) {
        // Pivot: the influence with the largest weight (ties: the lowest joint, rows are ascending).
        std::uint32_t pivot = off[i];
        for (std::uint32_t k = off[i] + 1; k < off[i + 1]; ++k)
            if (wt[k] > wt[pivot]) pivot = k;
        const float* qp = dual + 8 * static_cast<std::size_t>(jt[pivot]);
        float b[8] = {0};
        for (std::uint32_t k = off[i]; k < off[i + 1]; ++k) {
            const float* q = dual + 8 * static_cast<std::size_t>(jt[k]);
            const float d = q[0] * qp[0] + q[1] * qp[1] + q[2] * qp[2] + q[3] * qp[3];
            const float s = d < 0.0f ? -wt[k] : wt[k];
            for (int e = 0; e < 8; ++e) b[e] += s * q[e];
        }
        const float len = std::sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2] + b[3] * b[3]);
        const float inv = len > 0.0f ? 1.0f / len : 0.0f;
        const float w0 = b[0] * inv, x = b[1] * inv, y = b[2] * inv, z = b[3] * inv;
        const float we = b[4] * inv, ex = b[5] * inv, ey = b[6] * inv, ez = b[7] * inv;
        // Rotation of the unit quaternion (w0, x, y, z).
        const float r00 = 1 - 2 * (y * y + z * z), r01 = 2 * (x * y - w0 * z), r02 = 2 * (x * z + w0 * y);
        const float r10 = 2 * (x * y + w0 * z), r11 = 1 - 2 * (x * x + z * z), r12 = 2 * (y * z - w0 * x);
        const float r20 = 2 * (x * z - w0 * y), r21 = 2 * (y * z + w0 * x), r22 = 1 - 2 * (x * x + y * y);
        // t = 2 * vec(qe * conj(q0)) = 2 * (w0 * ve - we * v0 + v0 x ve)
        const float tx = 2 * (w0 * ex - we * x + (y * ez - z * ey));
        const float ty = 2 * (w0 * ey - we * y + (z * ex - x * ez));
        const float tz = 2 * (w0 * ez - we * z + (x * ey - y * ex));
        const float px = P[3 * i], py = P[3 * i + 1], pz = P[3 * i + 2];
        outP[3 * i + 0] = r00 * px + r01 * py + r02 * pz + tx;
        outP[3 * i + 1] = r10 * px + r11 * py + r12 * pz + ty;
        outP[3 * i + 2] = r20 * px + r21 * py + r22 * pz + tz;
        if (outN) {
            const float nx = N[3 * i], ny = N[3 * i + 1], nz = N[3 * i + 2];
            float* o = outN + 3 * i;
            o[0] = r00 * nx + r01 * ny + r02 * nz;
            o[1] = r10 * nx + r11 * ny + r12 * nz;
            o[2] = r20 * nx + r21 * ny + r22 * nz;
            normalize3(o);
        }
    }
}

// Below this many vertices a pose is skinned on one thread: starting threads costs more.
constexpr std::size_t kMinVerticesPerThread = 8192;

}  // namespace

void skin_range(Method method, const Weights& weights, const JointBlend& blend, const float* positions,
                const float* normals, std::size_t begin, std::size_t end, float* out_positions, float* out_normals) {
    if (method == Method::LBS)
        lbs_range(weights, blend.affine.data(), positions, normals, begin, end, out_positions, out_normals);
    else
        dqs_range(weights, blend.dual.data(), positions, normals, begin, end, out_positions, out_normals);
}

void skin(Method method, const Weights& weights, const JointBlend& blend, const float* positions, const float* normals,
          float* out_positions, float* out_normals, int threads) {
    const std::size_t V = weights.num_vertices();
    const int t = static_cast<int>(std::min<std::size_t>(resolve_threads(threads), std::max<std::size_t>(1, V / kMinVerticesPerThread)));
    parallel_for(V, t, [&](std::size_t b, std::size_t e, int) {
        skin_range(method, weights, blend, positions, normals, b, e, out_positions, out_normals);
    });
}

void skin_batch(Method method, const Skeleton& skeleton, const Weights& weights, const float* positions,
                const float* normals, const float* poses, std::size_t num_poses, const glm::vec3& root_translation,
                float* out, float* out_normals, int threads) {
    const std::size_t J = skeleton.num_joints();
    const std::size_t V = weights.num_vertices();
    const int t = resolve_threads(threads);
    auto prepare = [&](std::size_t n, Pose& pose, std::vector<glm::mat4>& mats, JointBlend& blend) {
        const float* p = poses + n * J * 3;
        for (std::size_t j = 0; j < J; ++j) pose.rotations[j] = glm::vec3(p[3 * j], p[3 * j + 1], p[3 * j + 2]);
        skeleton.skinning_matrices(pose, mats);
        prepare_blend(method, mats, blend);
    };
    if (num_poses >= static_cast<std::size_t>(t)) {
        parallel_for(num_poses, t, [&](std::size_t b, std::size_t e, int) {
            Pose pose{std::vector<glm::vec3>(J), root_translation};
            std::vector<glm::mat4> mats;
            JointBlend blend;
            for (std::size_t n = b; n < e; ++n) {
                prepare(n, pose, mats, blend);
                skin_range(method, weights, blend, positions, normals, 0, V, out + n * V * 3,
                           out_normals ? out_normals + n * V * 3 : nullptr);
            }
        });
        return;
    }
    Pose pose{std::vector<glm::vec3>(J), root_translation};
    std::vector<glm::mat4> mats;
    JointBlend blend;
    for (std::size_t n = 0; n < num_poses; ++n) {
        prepare(n, pose, mats, blend);
        skin(method, weights, blend, positions, normals, out + n * V * 3, out_normals ? out_normals + n * V * 3 : nullptr, t);
    }
}

}  // namespace pyskin
