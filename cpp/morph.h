// Morph targets (glTF 2.0 sec. 3.7.2.2, blend shapes): per target, sparse position and normal
// deltas added to the bind pose before skinning, v = v_bind + sum_k w_k d_k (smplx's lbs.py
// adds its blend shapes the same way, before the joints move anything).
//
// A target is a run of (vertex, dposition, dnormal) entries, vertices ascending; a face's target
// touches a few hundred vertices of thousands, so the cost of a set of weights is the entries of
// the targets whose weight is not zero, never V * K. The skinning kernels read the bind pose from
// a BlendLayout (positions, normals and the LBS tiles' copies of them): morph_layout writes the
// morphed bind pose into a copy of the model's layout, touching only the vertices that differ.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include <glm/vec3.hpp>

#include "blend_layout.h"

namespace pyskin {

struct MorphTargets {
    std::size_t num_vertices = 0;
    std::vector<std::uint32_t> offsets{0};  // (K+1) target k's entries: [offsets[k], offsets[k+1])
    std::vector<std::int32_t> vertex;       // (nnz) ascending within a target
    std::vector<glm::vec3> dposition;       // (nnz)
    std::vector<glm::vec3> dnormal;         // (nnz)
    std::size_t num_targets() const { return offsets.size() - 1; }
};

// Throws std::invalid_argument unless the targets are for num_vertices vertices: offsets from 0
// to nnz, not decreasing; vertices in [0, V), ascending within a target; deltas finite.
void check_morph_targets(const MorphTargets& targets, std::size_t num_vertices);

// True when any of the K weights is not zero (then the morphed layout is used).
bool any_weight(const float* weights, std::size_t K);

// `morphed` (a copy of `bind` made by the caller, or a layout a previous call left for the
// weights `previous`) becomes the bind pose morphed by `weights` (K each, finite): the vertices
// of every target active in `previous` or `weights` are set again from `bind` plus, target by
// target in ascending order, w_k * d_k. A vertex's result depends only on `weights`, never on
// `previous`; the work is the entries of the targets active in either. previous may be null
// (morphed is then a plain copy of bind). Returns false when a morphed position or normal is not
// finite (float32 cannot hold it; morphed then holds it: morph again with other weights).
bool morph_layout(const BlendLayout& bind, const MorphTargets& targets, const float* previous, const float* weights,
                  BlendLayout& morphed);

}  // namespace pyskin
