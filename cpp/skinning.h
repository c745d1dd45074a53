// Skinning: linear blend skinning (the SSD of 6.837) and dual quaternion skinning (Kavan et
// al. 2008) of positions and normals, for one pose or a batch of poses, over threads.
//   LBS: p' = sum_j w_j M_j p, n' = normalize(cof(A) n) with A the blended 3x3.
//   DQS: blend unit dual quaternions (signs flipped towards the largest-weight influence),
//        normalise, apply the rigid transform to p and n.
// M_j = T_j * inverse(B_j) are the skinning matrices (Skeleton::skinning_matrices). This file
// only schedules: the data is in blend_layout.h (per model) and joint_blend.h (per pose), the
// arithmetic in kernels.h. Work too small to pay for waking a thread runs on the calling
// thread; the rest is cut into shares of the vertices that any thread takes (parallel.h), and a
// vertex's result never depends on the thread count, the batch size or the path taken.
#pragma once
#include <cstddef>
#include <string>

#include <glm/vec3.hpp>

#include "blend_layout.h"
#include "joint_blend.h"
#include "method.h"
#include "morph.h"
#include "skeleton.h"

namespace pyskin {

// One pose, on up to `threads` threads (<= 0: one per core).
void skin(Method method, const BlendLayout& layout, const JointBlend& blend, float* out_positions, float* out_normals,
          int threads);

// What a batch's poses are: Euler angles (N, J, 3) radians, or every joint's posed local
// transform (N, J, 4, 4) row-major (Model::set_local_transforms).
enum class PoseKind { EulerAngles, LocalTransforms };

// N poses with a shared root translation, into out (N, V, 3), and the normals into
// out_normals (N, V, 3) unless it is null. Below eight poses, pose by pose over joint tiles;
// from eight, blocks of eight poses in the lanes (DQS: unless a pose's joint matrices are not
// all rigid, then pose by pose). Memory: O(J) per thread besides the outputs. Throws
// std::invalid_argument, before writing anything, if a value is NaN or infinite; RangeError
// (skeleton.h) for the first pose float32 cannot hold (Skeleton::check_range), after the
// others are written: checking every pose first would compute each one's transforms twice.
// morph_weights (N, K) for `morphs` (K targets), or null: each pose's bind pose is then morphed
// by its row first (morph.h). Poses whose row is all zero read `layout` itself; the others are
// skinned one by one, each from a copy of the layout morphed by its row (the same bits as
// Model::set_morph_weights then Model::skin).
void skin_batch(Method method, const Skeleton& skeleton, const BlendLayout& layout, const float* poses,
                std::size_t num_poses, const glm::vec3& root_translation, float* out, float* out_normals, int threads,
                PoseKind kind = PoseKind::EulerAngles, const MorphTargets* morphs = nullptr,
                const float* morph_weights = nullptr);

}  // namespace pyskin
