// Skeleton: the joint hierarchy of a .skel file. Parents come before their children, so the
// root is joint 0. Each joint keeps its rest (bind) local transform as a general rigid
// transform; a pose gives each joint Euler angles (radians, R = Rx*Ry*Rz) that replace the
// rest rotation's role in the upper-left 3x3 (posed local = rest * R, translation kept), and a
// translation added to the root.
#pragma once
#include <cstddef>
#include <string>
#include <vector>

#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>

namespace pyskin {

struct Pose {
    std::vector<glm::vec3> rotations;  // (J) Euler angles in radians
    glm::vec3 root_translation{0.0f};
};

// R = Rx(rx) * Ry(ry) * Rz(rz), as a 4x4 with zero translation.
glm::mat4 euler_xyz(float rx, float ry, float rz);

class Skeleton {
public:
    // parents[j] < j for j > 0, parents[0] == -1; rest_local[j] rigid.
    Skeleton(std::vector<int> parents, std::vector<glm::mat4> rest_local);

    std::size_t num_joints() const { return parents_.size(); }
    const std::vector<int>& parents() const { return parents_; }
    const std::vector<glm::mat4>& rest_local() const { return rest_local_; }

    // Joint-to-world for a pose, by a depth-first walk with a MatrixStack. out gets J entries.
    void joint_to_world(const Pose& pose, std::vector<glm::mat4>& out) const;
    // The bind pose (all rotations zero, no root translation) and its inverse.
    const std::vector<glm::mat4>& bind_joint_to_world() const { return bind_j2w_; }
    const std::vector<glm::mat4>& bind_world_to_joint() const { return bind_w2j_; }

    // Skinning matrices M_j = T_j * inverse(B_j), from a pose or from its joint-to-world
    // transforms T_j (J entries; out may be the same vector). out gets J entries.
    void skinning_matrices(const Pose& pose, std::vector<glm::mat4>& out) const;
    void skinning_matrices(const std::vector<glm::mat4>& joint_to_world, std::vector<glm::mat4>& out) const;

    Pose rest_pose() const { return Pose{std::vector<glm::vec3>(num_joints(), glm::vec3(0.0f)), glm::vec3(0.0f)}; }

private:
    std::vector<int> parents_;
    std::vector<glm::mat4> rest_local_;
    std::vector<std::vector<int>> children_;
    std::vector<glm::mat4> bind_j2w_;
    std::vector<glm::mat4> bind_w2j_;
};

// Parses a .skel file: one joint per line, "x y z parent". Throws ParseError.
Skeleton load_skel(const std::string& path);

}  // namespace pyskin
