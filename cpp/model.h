// Model: a skeleton, a bind-pose mesh and its weights, checked against each other, plus the
// current pose. Built from arrays however they were read (pyskin/model.py: every format's
// reader ends in Model.from_arrays, which ends here).
#pragma once
#include <cstddef>
#include <vector>

#include "mesh.h"
#include "morph.h"
#include "skeleton.h"
#include "skinning.h"
#include "weights.h"

namespace pyskin {

class Model {
public:
    // Throws std::invalid_argument unless the parts fit (V = 0 is a skeleton without a mesh): face indices in
    // [0, V), one weight row per vertex over the skeleton's weight columns (one per joint by default) (offsets from 0 to nnz,
    // joints ascending within a row), weights finite and >= 0. The weights are used as given;
    // stats describes the rows they came from (normalize_weights).
    // morphs: the mesh's morph targets (morph.h; none by default), checked against the mesh; their
    // weights start at zero (set_morph_weights).
    Model(Skeleton skeleton, Mesh mesh, Weights weights, WeightStats stats = {}, MorphTargets morphs = {});

    const Skeleton& skeleton() const { return skeleton_; }
    const Mesh& mesh() const { return mesh_; }
    const Weights& weights() const { return weights_; }
    const BlendLayout& blend_layout() const { return layout_; }
    const WeightStats& weight_stats() const { return stats_; }
    const std::vector<glm::vec3>& bind_normals() const { return bind_normals_; }
    std::size_t num_joints() const { return skeleton_.num_joints(); }
    std::size_t num_vertices() const { return mesh_.vertices.size(); }
    std::size_t num_faces() const { return mesh_.faces.size(); }

    // Pose. Angles in radians; j out of range -> std::out_of_range, non-finite ->
    // std::invalid_argument, a pose float32 cannot hold (Skeleton::check_range) -> RangeError.
    // A failed call leaves the pose unchanged. Each setter computes the pose's transforms (the
    // work skin() would do first) to check them; reset_pose needs no check (the constructor
    // checked the rest pose).
    //   set_local_transforms: every joint's posed local transform (J matrices, finite; the root
    //     translation is still added to the roots), the Euler angles all zero;
    //   set_rotation(j, ...): joint j back to rest_local[j] * R, the others as they were;
    //   set_pose: every joint back to Euler angles; reset_pose: the rest pose, no translation.
    const Pose& pose() const { return pose_; }
    void set_rotation(long long j, float rx, float ry, float rz);
    void set_pose(const float* rotations);  // (J, 3)
    void set_local_transforms(const std::vector<glm::mat4>& local);
    void set_root_translation(const glm::vec3& t);
    void reset_pose();
    // Every joint's posed local transform (Skeleton::posed_local), J entries.
    std::vector<glm::mat4> local_transforms() const;

    // Joint-to-world for the current pose.
    const std::vector<glm::mat4>& joint_to_world() const;

    // Morph target weights (K, finite, and the morphed bind pose within float32's range, else
    // std::invalid_argument and nothing changes). All zero:
    // skin() reads the bind layout itself (the same bits as a model without targets); else a
    // morphed copy of it, rebuilt here from the entries of the targets active before or now.
    const MorphTargets& morph_targets() const { return morphs_; }
    const std::vector<float>& morph_weights() const { return morph_weights_; }
    void set_morph_weights(const float* weights);  // (K)

    // Skins the current pose (morphed first, when a morph weight is not zero): out_positions
    // (V, 3), out_normals (V, 3) or null.
    void skin(Method method, float* out_positions, float* out_normals, int threads = 0) const;

private:
    void update() const;
    // Poses the model by `candidate` (swapped in) after computing and checking its transforms;
    // throws RangeError, leaving everything as it was, when float32 cannot hold them.
    void commit(Pose& candidate);

    Skeleton skeleton_;
    Mesh mesh_;
    Weights weights_;
    BlendLayout layout_;
    WeightStats stats_;
    std::vector<glm::vec3> bind_normals_;
    MorphTargets morphs_;
    std::vector<float> morph_weights_;  // (K)
    bool morph_active_ = false;         // a weight is not zero: the kernels read morphed_
    bool morphed_made_ = false;         // morphed_ is a layout for morph_weights_ of some earlier call
    std::vector<float> morphed_for_;    // the weights morphed_ was made for
    BlendLayout morphed_;
    Pose pose_;
    // Derived from the pose, refreshed lazily.
    mutable bool dirty_ = true;
    mutable std::vector<glm::mat4> j2w_;
    mutable std::vector<glm::mat4> skinning_;
    mutable JointBlend blend_[2];
    mutable bool blend_ready_[2] = {false, false};
    // commit's candidates, kept to save the allocations.
    Pose next_pose_;
    std::vector<glm::mat4> next_j2w_, next_skinning_;
};


}  // namespace pyskin
