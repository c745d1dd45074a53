// The skinning kernels, each with an AVX2 + FMA build and a portable one, and for LBS and the
// batch kernels an AVX-512 build too (cpu_features.h picks one per process). They write only
// the vertices they are given, so threads can share outputs.
//   * LBS, one pose (lbs_kernels.cpp): joint tiles, eight vertices in the lanes (sixteen in the
//     AVX-512 build), each joint's matrix broadcast once per tile, each lane's result written
//     in place.
//   * DQS, one pose (dqs_kernels.cpp): chunks of four vertices grouped by influence count, then
//     a branch-free structure-of-arrays pass that turns the blended dual quaternions into
//     matrices.
//   * DQS with stretched joints (dqs_kernels.cpp): poses in the lanes only, vertex by vertex;
//     a single pose fills all eight lanes.
//   * Both, a block of eight poses (sixteen in the AVX-512 build): poses in the lanes, so a
//     vertex's influences are read once per block and no lane gathers; results leave through
//     4 x 4 transposes.
// The batch kernels run the one-pose kernels' multiply-adds in the same order, so a vertex
// gets the same bits whether it is skinned alone, in a batch of any size, or on any number of
// threads (tests/test_kernels.py).
#pragma once
#include <cstddef>

#include "blend_layout.h"
#include "joint_blend.h"

namespace pyskin {

// LBS of joint tiles [begin, end) for one pose (the vertices they hold); out_normals may be null.
void lbs_tiles(const BlendLayout& layout, const JointBlend& blend, std::size_t begin, std::size_t end,
               float* out_positions, float* out_normals);

// DQS of chunks [begin, end) for one pose; out_normals may be null.
void dqs_chunks(const BlendLayout& layout, const JointBlend& blend, std::size_t begin, std::size_t end,
                float* out_positions, float* out_normals);


// Where the batch kernels write a block of poses: pose p's (V, 3) positions at positions[p]
// (and normals at normals[p] with with_normals), for p < lanes.
struct LaneOutputs {
    std::size_t lanes = 0;
    float* positions[kMaxPoseLanes] = {};
    float* normals[kMaxPoseLanes] = {};
    bool with_normals = false;
};

// Vertex blocks [begin, end) of the layout for a block of poses (poses.width of them).
void lbs_pose_block(const BlendLayout& layout, const PoseBlock& poses, std::size_t begin, std::size_t end,
                    const LaneOutputs& out);
void dqs_pose_block(const BlendLayout& layout, const PoseBlock& poses, std::size_t begin, std::size_t end,
                    const LaneOutputs& out);
// DQS of poses whose joint matrices are not all rigid (PoseBlock::stretch set in every lane):
// S = sum_j w_j S_j / sum_j w_j, then the blended rigid transform of the dual quaternions of
// (Q_j, t_j) applied to S p; normals: cof(S) n, rotated, normalised. Single poses run here too,
// in all eight lanes of JointBlend::stretched_lanes with lanes = 1.
void dqs_stretched_pose_block(const BlendLayout& layout, const PoseBlock& poses, std::size_t begin, std::size_t end,
                              const LaneOutputs& out);

}  // namespace pyskin
