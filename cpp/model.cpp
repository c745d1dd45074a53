#include "model.h"

#include <cmath>
#include <stdexcept>

#include "parse_error.h"

namespace pyskin {

Model::Model(Skeleton skeleton, Mesh mesh, Weights weights, WeightStats stats)
    : skeleton_(std::move(skeleton)), mesh_(std::move(mesh)), weights_(std::move(weights)),
      stats_(stats),
      pose_(skeleton_.rest_pose()) {
    if (weights_.num_vertices() != mesh_.vertices.size() || weights_.num_joints != skeleton_.num_joints())
        throw std::invalid_argument("Model: weights do not match the mesh and skeleton");
    bind_normals_.resize(mesh_.vertices.size());
    vertex_normals(mesh_.vertices.data(), mesh_.vertices.size(), mesh_.faces.data(), mesh_.faces.size(),
                   bind_normals_.data());
    layout_ = make_blend_layout(weights_, reinterpret_cast<const float*>(mesh_.vertices.data()),
                                reinterpret_cast<const float*>(bind_normals_.data()));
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
    pose_.rotations[j] = glm::vec3(rx, ry, rz);
    dirty_ = true;
}

void Model::set_pose(const float* r) {
    const std::size_t J = num_joints();
    for (std::size_t j = 0; j < J; ++j) check_angles(r[3 * j], r[3 * j + 1], r[3 * j + 2]);
    for (std::size_t j = 0; j < J; ++j) pose_.rotations[j] = glm::vec3(r[3 * j], r[3 * j + 1], r[3 * j + 2]);
    dirty_ = true;
}

void Model::set_root_translation(const glm::vec3& t) {
    if (!std::isfinite(t.x) || !std::isfinite(t.y) || !std::isfinite(t.z))
        throw std::invalid_argument("root translation must be finite");
    pose_.root_translation = t;
    dirty_ = true;
}

void Model::reset_pose() {
    pose_ = skeleton_.rest_pose();
    dirty_ = true;
}

void Model::update() const {
    if (!dirty_) return;
    skeleton_.joint_to_world(pose_, j2w_);
    skinning_.resize(j2w_.size());
    const auto& w2j = skeleton_.bind_world_to_joint();
    for (std::size_t j = 0; j < j2w_.size(); ++j) skinning_[j] = j2w_[j] * w2j[j];
    blend_ready_[0] = blend_ready_[1] = false;
    dirty_ = false;
}

const std::vector<glm::mat4>& Model::joint_to_world() const {
    update();
    return j2w_;
}

void Model::skin(Method method, float* out_positions, float* out_normals, int threads) const {
    update();
    const int m = static_cast<int>(method);
    if (!blend_ready_[m]) {
        prepare_blend(method, skinning_, blend_[m]);
        blend_ready_[m] = true;
    }
    pyskin::skin(method, layout_, blend_[m], out_positions, out_normals, threads);
}

Model load_model(const std::string& skel_path, const std::string& obj_path, const std::string& attach_path,
                 bool normalize) {
    Skeleton skeleton = load_skel(skel_path);
    if (skeleton.num_joints() < 2)
        throw ParseError(skel_path, 0, "a skinned model needs at least 2 joints: the root carries no weight");
    Mesh mesh = load_obj(obj_path);
    WeightStats stats;
    Weights weights = load_attach(attach_path, skeleton.num_joints(), mesh.vertices.size(), normalize, &stats);
    return Model(std::move(skeleton), std::move(mesh), std::move(weights), stats);
}

}  // namespace pyskin
