// BlendLayout: a model's weights and bind pose arranged for the skinning kernels.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include "weights.h"

namespace pyskin {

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

    // LBS joint tiles: `tile` vertices side by side (8, or 16 for the AVX-512 build:
    // widest_lanes()), each group of kTileGroupVertices consecutive vertices sorted by their
    // set of joints so that a tile's union of joints is barely larger than one vertex's set.
    // Per tile and joint of the union, one weight per lane (0 where the lane's vertex lacks the
    // joint): each joint's matrix is broadcast once for the whole tile, and no lane gathers.
    // The kernel writes each lane's 12 bytes in place, so a group's tiles write all over its
    // range: groups are what threads take, and a group's 48 KB of positions is a whole number
    // of cache lines. Model1, 16 lanes: groups of 512 vertices need 6,383 tile-joint entries,
    // of 2,048 5,317, of 4,096 5,081 (the whole mesh: 4,803); one pose takes 22 us with groups
    // of 4,096 or 8,192, 23 with 2,048, 25.5 with the 512-vertex blocks.
    static constexpr std::size_t kTileGroupVertices = 4096;
    std::size_t tile = 8;
    std::vector<std::int32_t> tile_vertex;   // (T * tile) the vertex of each lane, or -1
    std::vector<std::uint32_t> tile_offset;  // (T+1) start of each tile's entries in tile_joint
    std::vector<std::int32_t> tile_joint;    // (E) ascending within a tile
    std::vector<float> tile_weight;          // (E * tile)
    std::vector<std::uint32_t> tile_group;   // (G+1) the first tile of each group
    std::vector<float> tile_position;        // (T, 3, tile) the lanes' bind x, y, z (padding: vertex 0)
    std::vector<float> tile_normal;          // (T, 3, tile) the same for the bind normals
    std::vector<std::uint32_t> tile_slot;    // (V) each vertex's x in tile_position (y, z: + tile, + 2 tile)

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
    // The same for the LBS batch kernel, each joint as the byte offset of its rows in a block
    // of eight poses (PoseBlock::matrix_rows, 12 x 8 floats a joint; twice that with sixteen
    // lanes): the loop over a vertex's influences then needs no multiply for the address
    // (Model1 batches 2 to 7% faster).
    struct RowInfluence {
        std::uint32_t offset;
        float weight;
    };
    std::vector<RowInfluence> lbs_influences;
    std::vector<std::int32_t> vertex_pivot;    // (V) each vertex's largest-weight joint (DQS)

};

// The layout of `weights` for the bind positions and normals (V, 3) of the same vertices, with
// joint tiles of tile_width (8 or 16) vertices.
BlendLayout make_blend_layout(const Weights& weights, const float* positions, const float* normals,
                              std::size_t tile_width);

}  // namespace pyskin
