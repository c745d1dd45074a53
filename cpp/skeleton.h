// Skeleton: a joint hierarchy (a tree or a forest). Parents come before their children, so
// joint 0 is a root; any joint with parent -1 is one. Each joint keeps its rest local
// transform, any affine transform with an invertible 3x3 (rotation, translation and positive,
// possibly non-uniform scale or shear); a pose gives each joint either Euler angles (radians,
// R = Rx*Ry*Rz: posed local = rest * R, translation kept) or its posed local transform
// directly, and a translation added to every root. The inverse bind matrices are the inverse
// of the rest pose's joint-to-world transforms unless they are given (glTF files give them).
//
// Weight columns: skinning blends per column, not per joint. Column c is (joint(c), its
// inverse bind matrix IBM_c) and its skinning matrix is M_c = T_joint(c) * IBM_c, so two glTF
// skins may bind one joint with different matrices, and a mesh that follows a node rigidly is
// weight 1 on a column (that node, the inverse of its rest world transform). By default there
// is one column per joint, column j = (j, inverse(B_j)): what every model had before columns.
#pragma once
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>

namespace pyskin {

struct Pose {
    std::vector<glm::vec3> rotations;  // (J) Euler angles in radians
    glm::vec3 root_translation{0.0f};
    // Joints whose posed local transform is given directly: where use_local[j] is set, local[j]
    // is joint j's posed local transform and rotations[j] is not used. Both are empty when no
    // joint is (the Euler pose), else J entries each.
    std::vector<glm::mat4> local;
    std::vector<unsigned char> use_local;
};

// What float32 cannot hold in a pose (docs/conventions.md, "What float32 holds"): the first
// joint, in index order, whose joint-to-world transform T_j or skinning matrix M_j has an entry
// that is not finite, or whose M_j has a 3x3 with det <= 0 (computed in double from its float32
// entries: a scale that underflowed). value: the entry of largest magnitude, recomputed in
// double along the joint's chain (for an overflow), or the determinant (for a singular M_j).
enum class RangeProblem { None = 0, WorldOverflow = 1, SkinningOverflow = 2, SkinningSingular = 3 };
struct RangeCheck {
    long long joint = -1;
    RangeProblem problem = RangeProblem::None;
    double value = 0.0;
    long long pose = -1;  // which pose of a batch (skin_batch), else -1
};

// Thrown for a pose (or a rest pose) float32 cannot hold; the bindings raise it as
// pyskin._checks.RangeError (a ValueError), which names the joint.
class RangeError : public std::invalid_argument {
public:
    explicit RangeError(const RangeCheck& c)
        : std::invalid_argument("joint " + std::to_string(c.joint) + ": a transform float32 cannot hold"), check(c) {}
    RangeCheck check;
};

// R = Rx(rx) * Ry(ry) * Rz(rz), as a 4x4 with zero translation.
glm::mat4 euler_xyz(float rx, float ry, float rz);

class Skeleton {
public:
    // parents[j] == -1 (a root) or 0 <= parents[j] < j; rest_local[j] affine with an
    // invertible 3x3 (pyskin/_checks.py checks it). columns: each weight column's joint, or
    // empty for one column per joint (0 .. J-1). inverse_bind: one world-to-joint bind
    // transform per column, or empty to take the inverse of the rest pose's joint-to-world of
    // each column's joint.
    Skeleton(std::vector<int> parents, std::vector<glm::mat4> rest_local, std::vector<glm::mat4> inverse_bind = {},
             std::vector<int> columns = {});

    std::size_t num_joints() const { return parents_.size(); }
    // C, the number of weight columns, each column's joint and its inverse bind matrix.
    std::size_t num_columns() const { return columns_.size(); }
    const std::vector<int>& columns() const { return columns_; }
    const std::vector<glm::mat4>& column_inverse_bind() const { return column_w2j_; }
    // Whether column j is joint j's for every joint (the default).
    bool one_column_per_joint() const { return identity_columns_; }
    const std::vector<int>& parents() const { return parents_; }
    const std::vector<glm::mat4>& rest_local() const { return rest_local_; }

    // Joint j's posed local transform, without the root translation: local[j] where the pose
    // gives it, else rest_local[j] * R(rotations[j]).
    glm::mat4 posed_local(const Pose& pose, std::size_t j) const;
    // Joint-to-world for a pose, by a depth-first walk with a MatrixStack from each root in
    // index order (the root translation added to each root's translation). out gets J entries.
    void joint_to_world(const Pose& pose, std::vector<glm::mat4>& out) const;
    // B_j = inverse(inverse_bind_j) and inverse_bind_j, per joint (J entries). Without given
    // inverse bind matrices, B_j is the rest pose's joint-to-world (all rotations zero, no root
    // translation); with columns, it is the inverse of the first column of joint j, or the rest
    // pose's joint-to-world for a joint without a column. The
    // inverses are taken in double: in float32 the determinant of a 3x3 scaled by 1e-16
    // underflows (1e-48) though its inverse (1e16) is a float32.
    const std::vector<glm::mat4>& bind_joint_to_world() const { return bind_j2w_; }
    const std::vector<glm::mat4>& bind_world_to_joint() const { return bind_w2j_; }
    // Whether the inverse bind matrices were given rather than computed from the rest pose.
    bool explicit_inverse_bind() const { return explicit_inverse_bind_; }

    // Skinning matrices M_c = T_joint(c) * IBM_c, one per column, from a pose or from its
    // joint-to-world transforms T_j (J entries; out may be the same vector). out gets C entries.
    void skinning_matrices(const Pose& pose, std::vector<glm::mat4>& out) const;
    void skinning_matrices(const std::vector<glm::mat4>& joint_to_world, std::vector<glm::mat4>& out) const;

    // The range check above for a pose and its transforms (joint_to_world, skinning_matrices):
    // joints in index order, each T_j and then the M_c of its columns; .joint is the joint.
    RangeCheck check_range(const Pose& pose, const std::vector<glm::mat4>& joint_to_world,
                           const std::vector<glm::mat4>& skinning) const;

    Pose rest_pose() const {
        Pose p;
        p.rotations.assign(num_joints(), glm::vec3(0.0f));
        return p;
    }

private:
    std::vector<int> parents_;
    std::vector<glm::mat4> rest_local_;
    std::vector<std::vector<int>> children_;
    std::vector<glm::mat4> bind_j2w_;
    std::vector<glm::mat4> bind_w2j_;
    std::vector<int> roots_;
    std::vector<int> columns_;                    // (C) each column's joint
    std::vector<glm::mat4> column_w2j_;           // (C) each column's inverse bind matrix
    std::vector<std::vector<int>> joint_columns_;  // (J) the columns of each joint, ascending
    bool identity_columns_ = true;
    bool explicit_inverse_bind_ = false;
};

// Parses a .skel file: one joint per line, "x y z parent". Throws ParseError.
Skeleton load_skel(const std::string& path);

}  // namespace pyskin
