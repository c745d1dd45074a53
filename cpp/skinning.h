// Skinning: linear blend skinning (the SSD of 6.837) and dual quaternion skinning (Kavan et
// al. 2008) of positions and normals, for one pose or a batch of poses.
//   LBS: p' = sum_j w_j M_j p, n' = normalize(cof(A) n) with A the blended 3x3.
//   DQS: blend unit dual quaternions (signs flipped towards the largest-weight influence),
//        normalise, apply the rigid transform to p and n.
// M_j = T_j * inverse(B_j) are the skinning matrices (Skeleton::skinning_matrices).
//
// Three kernels, each with an AVX2 + FMA build and a portable one (PYSKIN_SIMD=generic):
//   * LBS, one pose: joint tiles (below), eight vertices in the lanes, each joint's matrix
//     broadcast once per tile.
//   * A batch of three poses or more: eight poses in the lanes, so a vertex's influences are
//     read once per eight poses and no lane gathers; results leave through 4 x 4 transposes.
//   * DQS, one pose: chunks of four vertices grouped by influence count, then a branch-free
//     structure-of-arrays pass that turns the blended dual quaternions into matrices.
// The batch kernels run the one-pose kernels' multiply-adds in the same order, so a vertex
// gets the same bits whether it is skinned alone, in a batch of any size, or on any number
// of threads (tests/test_kernels.py).
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>

#include "skeleton.h"
#include "weights.h"

namespace pyskin {

enum class Method { LBS, DQS };

Method parse_method(const std::string& name);  // "lbs" or "dqs"; std::invalid_argument otherwise

// Everything the kernels read besides the pose, built once per model: the bind pose and the
// weights rearranged three ways (DQS chunks, LBS joint tiles, and vertex by vertex for the
// batch kernels). The per-vertex results do not depend on the arrangement.
//
// DQS chunks: vertices grouped by influence count, in chunks of kLanes vertices blended side
// by side. Each chunk holds its count and, k-major, the joints and weights of its lanes;
// padding lanes have vertex -1 and weight 0. Grouping by count keeps the inner loop's trip
// count predictable, and the lanes are independent chains of multiply-adds.
struct BlendLayout {
    static constexpr std::size_t kLanes = 4;
    // Vertices are grouped in blocks of kBlockVertices consecutive indices, sorted by count
    // within a block: threads take whole blocks, so no two write the same cache lines.
    static constexpr std::size_t kBlockVertices = 512;
    std::size_t num_vertices = 0;
    std::size_t num_joints = 0;
    std::vector<std::uint32_t> count;   // (C) influences per lane of each chunk
    std::vector<std::uint32_t> offset;  // (C+1) start of each chunk in joints/weights
    std::vector<std::int32_t> vertex;   // (C * kLanes) the vertex of each lane, or -1
    std::vector<std::int32_t> pivot;    // (C * kLanes) the lane's largest-weight joint (DQS)
    std::vector<std::int32_t> joints;   // (sum of count * kLanes)
    std::vector<float> weights;         // (sum of count * kLanes)
    std::vector<std::uint32_t> block;   // (B+1) the first chunk of each block of vertices

    // LBS joint tiles: kTile vertices of a block side by side, the block's vertices sorted by
    // their set of joints so that a tile's union of joints is barely larger than one vertex's
    // set. Per tile and joint of the union, one weight per lane (0 where the lane's vertex lacks
    // the joint): each joint's matrix is broadcast once for the whole tile, and no lane gathers.
    static constexpr std::size_t kTile = 8;
    std::vector<std::int32_t> tile_vertex;   // (T * kTile) the vertex of each lane, or -1
    std::vector<std::uint32_t> tile_offset;  // (T+1) start of each tile's entries in tile_joint
    std::vector<std::int32_t> tile_joint;    // (E) ascending within a tile
    std::vector<float> tile_weight;          // (E * kTile)
    std::vector<std::uint32_t> tile_block;   // (B+1) the first tile of each block of vertices
    std::vector<float> tile_position;        // (T, 3, kTile) the lanes' bind x, y, z (padding: vertex 0)
    std::vector<float> tile_normal;          // (T, 3, kTile) the same for the bind normals

    // The bind pose the layout was made for, (V, 3) each: the kernels read it from here.
    std::vector<float> positions;
    std::vector<float> normals;

    // The same weights vertex by vertex, for the batch kernel that puts poses in the lanes.
    struct Influence {
        std::int32_t joint;
        float weight;
    };
    std::vector<std::uint32_t> vertex_offset;  // (V+1) influences of vertex i: [vertex_offset[i], vertex_offset[i+1])
    std::vector<Influence> influences;         // in each vertex's weight order
    std::vector<std::int32_t> vertex_pivot;    // (V) each vertex's largest-weight joint (DQS)

    std::size_t num_chunks() const { return count.size(); }
};

// The layout of `weights` for the bind positions and normals (V, 3) of the same vertices.
BlendLayout make_blend_layout(const Weights& weights, const float* positions, const float* normals);

// Per-joint data ready for blending, computed once per pose.
struct JointBlend {
    std::vector<float> affine;  // (J, 16): the 4 columns of M_j's rows 0..2, each padded to 4 floats (LBS)
    std::vector<float> dual;    // (J, 8): q0 (w, x, y, z) then qe (w, x, y, z) (DQS)
    std::vector<float> sign;    // (J, J): -1 where dot(q0_i, q0_j) < 0, else 1 (DQS)
};

void prepare_blend(Method method, const std::vector<glm::mat4>& skinning_matrices, JointBlend& out);

// Skins the vertices of blocks [begin, end) of the layout into out_positions/out_normals
// (V, 3); out_normals may be null.
void skin_blocks(Method method, const BlendLayout& layout, const JointBlend& blend, std::size_t begin,
                 std::size_t end, float* out_positions, float* out_normals);

// One pose, split over threads by blocks of vertices.
void skin(Method method, const BlendLayout& layout, const JointBlend& blend, float* out_positions, float* out_normals,
          int threads);

// N poses (N, J, 3) radians with a shared root translation, into out (N, V, 3), and the
// normals into out_normals (N, V, 3) unless it is null. From three poses, blocks of eight
// poses in the lanes; threads take (pose block, vertex segment) items, one segment per
// block when there are enough blocks. Memory: O(J) per thread besides the outputs.
// Throws std::invalid_argument, before writing anything, if an angle is NaN or infinite.
void skin_batch(Method method, const Skeleton& skeleton, const BlendLayout& layout, const float* poses,
                std::size_t num_poses, const glm::vec3& root_translation, float* out, float* out_normals, int threads);

}  // namespace pyskin
