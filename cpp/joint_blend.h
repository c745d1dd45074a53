// The per-pose data the skinning kernels blend, computed once per pose from the skinning
// matrices M_j = T_j * inverse(B_j): for one pose (JointBlend), and for a block of eight or
// sixteen poses side by side, one per lane (PoseBlock, for the batch kernels).
#pragma once
#include <cstddef>
#include <memory>
#include <vector>

#include <glm/mat4x4.hpp>

#include "method.h"
#include "simd.h"

namespace pyskin {

struct PoseBlock;

struct JointBlend {
    std::vector<float> matrix_columns;    // (J, 16): M_j's columns 0..3, each its rows 0..2 and a 0 (LBS)
    std::vector<float> dual_quaternions;  // (J, 8): q0 (w, x, y, z) then qe (w, x, y, z) of M_j (DQS)
    std::vector<float> flip_signs;        // (J, J): -1 where dot(q0_i, q0_j) < 0, else 1 (DQS)
    // DQS of joint matrices that are not all rigid (Kavan et al. 2008 on scale): each M_j's 3x3
    // is split as Q_j S_j (polar decomposition, Q_j a rotation, S_j symmetric positive
    // definite); dual_quaternions then hold (Q_j, t_j) and stretch holds S_j, (J, 9) row-major.
    // Empty when every M_j is rigid (is_rigid): the rigid kernels, with no stretch at all.
    std::vector<float> stretch;
    // With stretch: this pose in all eight lanes of a PoseBlock. Stretched DQS has one kernel,
    // the poses-in-lanes one, for single poses too (which then use lane 0 only, at about the
    // cost of a scalar loop): one piece of code gives a pose the same bits alone and in any
    // batch, whatever the compiler contracts or vectorises. Shared and never changed once made
    // (a new pose makes a new one), so copies of a JointBlend may share it.
    std::shared_ptr<const PoseBlock> stretched_lanes;
};

// How far a skinning matrix's 3x3 A may be from a rotation, max |A^T A - I|, for DQS to
// treat it as rigid. Float32 round-off in a rigid chain is ~1e-6; a stretch below this moves a
// point by less than 1e-5 of its distance from the joint.
constexpr float kRigidTolerance = 1e-5f;
bool is_rigid(const std::vector<glm::mat4>& skinning_matrices);

// The blend of one pose. with_lanes: also make stretched_lanes when the pose is stretched (the
// batch kernels, which put the pose in a lane of their own block, do without).
void prepare_blend(Method method, const std::vector<glm::mat4>& skinning_matrices, JointBlend& out,
                   bool with_lanes = true);

// Poses in the lanes: lane p of every entry belongs to pose p of a block of `width` poses.
// Blocks are eight wide (one AVX2 register), or sixteen where the AVX-512 build runs
// (widest_lanes(), cpu_features.h); kMaxPoseLanes bounds both.
constexpr std::size_t kPoseLanes = 8;
constexpr std::size_t kMaxPoseLanes = 16;

struct PoseBlock {
    std::size_t width = kPoseLanes;  // poses side by side; every array holds `width` floats per entry
    AlignedFloats matrix_rows;       // (J, 12): row r, column c of M_j at 4r + c (LBS)
    AlignedFloats dual_quaternions;  // (J, 8) as JointBlend::dual_quaternions (DQS)
    AlignedFloats flip_signs;        // (J, J) as JointBlend::flip_signs (DQS)
    AlignedFloats stretch;           // (J, 9) as JointBlend::stretch (DQS; a lane of a rigid pose keeps old values)

    // Sizes the arrays for J joints and `width` lanes (zeroed).
    void resize(Method method, std::size_t num_joints, std::size_t width);
    // Puts one pose's blend into lane p.
    void set_lane(Method method, std::size_t p, const JointBlend& blend);
};

}  // namespace pyskin
