#include "model.h"

#include "cpu_features.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>

namespace pyskin {

namespace {

[[noreturn]] void invalid(const std::string& what) { throw std::invalid_argument("Model: " + what); }

// The checks that keep the normals and the blend layout inside their arrays (pyskin/_checks.py
// checks the same before anything reaches C++, with messages that name the array).
void check_parts(const Skeleton& skeleton, const Mesh& mesh, const Weights& w) {
    const std::size_t V = mesh.vertices.size(), J = skeleton.num_columns();  // weights index columns
    // V == 0 is a skeleton-only model (a BVH file): posing works, skinning gives (N, 0, 3).
    if (V > static_cast<std::size_t>(INT32_MAX)) invalid("too many vertices for int32 face indices");
    for (const Triangle& t : mesh.faces)
        for (std::int32_t v : t.v)
            if (v < 0 || static_cast<std::size_t>(v) >= V) invalid("face index " + std::to_string(v) + " out of range");
    if (w.num_joints != J) invalid("the weights are for " + std::to_string(w.num_joints) + " columns, not " + std::to_string(J));
    if (w.offsets.empty() || w.num_vertices() != V) invalid("the weights need one row per vertex");
    if (w.offsets.front() != 0 || w.offsets.back() != w.joints.size() || w.weights.size() != w.joints.size())
        invalid("the weight offsets do not span the joints and weights");
    for (std::size_t i = 0; i < V; ++i) {
        if (w.offsets[i] > w.offsets[i + 1]) invalid("the weight offsets decrease");
        for (std::uint32_t k = w.offsets[i]; k < w.offsets[i + 1]; ++k) {
            if (w.joints[k] < 0 || static_cast<std::size_t>(w.joints[k]) >= J) invalid("a weight's joint is out of range");
            if (k > w.offsets[i] && w.joints[k] <= w.joints[k - 1]) invalid("a row's joints are not ascending");
            if (!(w.weights[k] >= 0.0f) || !std::isfinite(w.weights[k])) invalid("a weight is negative or not finite");
        }
    }
}

}  // namespace


Model::Model(Skeleton skeleton, Mesh mesh, Weights weights, WeightStats stats, MorphTargets morphs)
    : skeleton_(std::move(skeleton)), mesh_(std::move(mesh)), weights_(std::move(weights)),
      stats_(stats), morphs_(std::move(morphs)),
      pose_(skeleton_.rest_pose()) {
    check_parts(skeleton_, mesh_, weights_);
    if (morphs_.num_targets() == 0) morphs_.num_vertices = mesh_.vertices.size();
    check_morph_targets(morphs_, mesh_.vertices.size());
    morph_weights_.assign(morphs_.num_targets(), 0.0f);
    bind_normals_.resize(mesh_.vertices.size());
    vertex_normals(mesh_.vertices.data(), mesh_.vertices.size(), mesh_.faces.data(), mesh_.faces.size(),
                   bind_normals_.data());
    layout_ = make_blend_layout(weights_, reinterpret_cast<const float*>(mesh_.vertices.data()),
                                reinterpret_cast<const float*>(bind_normals_.data()), widest_lanes());
    Pose rest = skeleton_.rest_pose();
    commit(rest);  // the rest pose must be one float32 holds (pyskin/_checks.py checks it first, naming the file)
}

void Model::commit(Pose& candidate) {
    skeleton_.joint_to_world(candidate, next_j2w_);
    skeleton_.skinning_matrices(next_j2w_, next_skinning_);
    const RangeCheck c = skeleton_.check_range(candidate, next_j2w_, next_skinning_);
    if (c.joint >= 0) throw RangeError(c);
    std::swap(pose_, candidate);
    j2w_.swap(next_j2w_);
    skinning_.swap(next_skinning_);
    blend_ready_[0] = blend_ready_[1] = false;
    dirty_ = false;
}

static void check_angles(float rx, float ry, float rz) {
    if (!std::isfinite(rx) || !std::isfinite(ry) || !std::isfinite(rz))
        throw std::invalid_argument("rotation angles must be finite");
}

void Model::set_rotation(long long j, float rx, float ry, float rz) {
    if (j < 0 || j >= static_cast<long long>(num_joints()))
        throw std::out_of_range("joint index " + std::to_string(j) + " out of range for " + std::to_string(num_joints()) +
                                " joints");
    check_angles(rx, ry, rz);
    next_pose_ = pose_;
    next_pose_.rotations[j] = glm::vec3(rx, ry, rz);
    if (!next_pose_.use_local.empty()) next_pose_.use_local[j] = 0;
    commit(next_pose_);
}

void Model::set_pose(const float* r) {
    const std::size_t J = num_joints();
    for (std::size_t j = 0; j < J; ++j) check_angles(r[3 * j], r[3 * j + 1], r[3 * j + 2]);
    next_pose_.rotations.resize(J);
    for (std::size_t j = 0; j < J; ++j) next_pose_.rotations[j] = glm::vec3(r[3 * j], r[3 * j + 1], r[3 * j + 2]);
    next_pose_.root_translation = pose_.root_translation;
    next_pose_.local.clear();
    next_pose_.use_local.clear();
    commit(next_pose_);
}

void Model::set_local_transforms(const std::vector<glm::mat4>& local) {
    const std::size_t J = num_joints();
    if (local.size() != J) throw std::invalid_argument("local transforms: need one per joint");
    for (std::size_t j = 0; j < J; ++j)
        for (int c = 0; c < 4; ++c)
            for (int r = 0; r < 4; ++r)
                if (!std::isfinite(local[j][c][r]))
                    throw std::invalid_argument("local transform of joint " + std::to_string(j) + " must be finite");
    next_pose_.local = local;
    next_pose_.use_local.assign(J, 1);
    next_pose_.rotations.assign(J, glm::vec3(0.0f));
    next_pose_.root_translation = pose_.root_translation;
    commit(next_pose_);
}

std::vector<glm::mat4> Model::local_transforms() const {
    std::vector<glm::mat4> out(num_joints());
    for (std::size_t j = 0; j < out.size(); ++j) out[j] = skeleton_.posed_local(pose_, j);
    return out;
}

void Model::set_root_translation(const glm::vec3& t) {
    if (!std::isfinite(t.x) || !std::isfinite(t.y) || !std::isfinite(t.z))
        throw std::invalid_argument("root translation must be finite");
    next_pose_ = pose_;
    next_pose_.root_translation = t;
    commit(next_pose_);
}

void Model::reset_pose() {
    pose_ = skeleton_.rest_pose();  // every joint back to Euler angles
    dirty_ = true;
}

void Model::update() const {
    if (!dirty_) return;
    skeleton_.joint_to_world(pose_, j2w_);
    skeleton_.skinning_matrices(j2w_, skinning_);
    blend_ready_[0] = blend_ready_[1] = false;
    dirty_ = false;
}

const std::vector<glm::mat4>& Model::joint_to_world() const {
    update();
    return j2w_;
}

void Model::set_morph_weights(const float* w) {
    const std::size_t K = morphs_.num_targets();
    for (std::size_t k = 0; k < K; ++k)
        if (!std::isfinite(w[k])) throw std::invalid_argument("morph weight " + std::to_string(k) + " must be finite");
    if (!any_weight(w, K)) {  // morphed_ stays as it is, for the next weights to start from
        morph_weights_.assign(w, w + K);
        morph_active_ = false;
        return;
    }
    if (!morphed_made_) {
        morphed_ = layout_;
        morphed_for_.assign(K, 0.0f);
        morphed_made_ = true;
    }
    if (!morph_layout(layout_, morphs_, morphed_for_.data(), w, morphed_)) {
        morph_layout(layout_, morphs_, w, morphed_for_.data(), morphed_);  // back as it was (finite then)
        throw std::invalid_argument("morph weights: a morphed vertex or normal is beyond float32's range");
    }
    morph_weights_.assign(w, w + K);
    morph_active_ = true;
    morphed_for_ = morph_weights_;
}

void Model::skin(Method method, float* out_positions, float* out_normals, int threads) const {
    update();
    const int m = static_cast<int>(method);
    if (!blend_ready_[m]) {
        prepare_blend(method, skinning_, blend_[m]);
        blend_ready_[m] = true;
    }
    pyskin::skin(method, morph_active_ ? morphed_ : layout_, blend_[m], out_positions, out_normals, threads);
}

}  // namespace pyskin
