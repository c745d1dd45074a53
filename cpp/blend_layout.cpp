#include "blend_layout.h"

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

namespace pyskin {

BlendLayout make_blend_layout(const Weights& w, const float* positions, const float* normals,
                              std::size_t tile_width) {
    constexpr std::uint32_t kRowBytes = 12 * 8 * sizeof(float);  // one joint's rows in a block of eight poses
    constexpr std::size_t kMaxJoints = std::numeric_limits<std::uint32_t>::max() / kRowBytes;
    if (w.num_joints > kMaxJoints) throw std::length_error("more than " + std::to_string(kMaxJoints) + " joints");
    constexpr std::size_t L = BlendLayout::kLanes;
    BlendLayout out;
    out.num_vertices = w.num_vertices();
    out.num_joints = w.num_joints;
    out.tile = tile_width;
    out.offset.push_back(0);
    out.block.push_back(0);
    out.tile_offset.push_back(0);
    out.tile_group.push_back(0);
    std::vector<std::vector<std::int32_t>> by_count;
    for (std::size_t b0 = 0; b0 < out.num_vertices; b0 += BlendLayout::kBlockVertices) {
        const std::size_t b1 = std::min(out.num_vertices, b0 + BlendLayout::kBlockVertices);
        // This block's vertices by influence count (stable: ascending index within a count).
        for (auto& v : by_count) v.clear();
        for (std::size_t i = b0; i < b1; ++i) {
            const std::size_t c = w.offsets[i + 1] - w.offsets[i];
            if (c >= by_count.size()) by_count.resize(c + 1);
            by_count[c].push_back(static_cast<std::int32_t>(i));
        }
        for (std::size_t c = 0; c < by_count.size(); ++c) {
            const auto& verts = by_count[c];
            for (std::size_t first = 0; first < verts.size(); first += L) {
                out.count.push_back(static_cast<std::uint32_t>(c));
                const std::size_t base = out.joints.size();
                out.joints.resize(base + c * L, 0);
                out.weights.resize(base + c * L, 0.0f);
                for (std::size_t lane = 0; lane < L; ++lane) {
                    const bool real = first + lane < verts.size();
                    const std::int32_t v = real ? verts[first + lane] : -1;
                    out.vertex.push_back(v);
                    std::int32_t pivot = 0;
                    if (real) {
                        float largest = -1.0f;
                        for (std::uint32_t k = w.offsets[v], e = 0; k < w.offsets[v + 1]; ++k, ++e) {
                            out.joints[base + e * L + lane] = w.joints[k];
                            out.weights[base + e * L + lane] = w.weights[k];
                            if (w.weights[k] > largest) largest = w.weights[k], pivot = w.joints[k];  // ties: lowest
                        }
                    }
                    out.pivot.push_back(pivot);
                }
                out.offset.push_back(static_cast<std::uint32_t>(out.joints.size()));
            }
        }
        out.block.push_back(static_cast<std::uint32_t>(out.count.size()));
    }
    // Joint tiles: each group's vertices sorted by their joint set (then index).
    auto joints_of = [&](std::int32_t v) {
        return std::make_pair(w.joints.begin() + w.offsets[v], w.joints.begin() + w.offsets[v + 1]);
    };
    for (std::size_t g0 = 0; g0 < out.num_vertices; g0 += BlendLayout::kTileGroupVertices) {
        const std::size_t g1 = std::min(out.num_vertices, g0 + BlendLayout::kTileGroupVertices);
        std::vector<std::int32_t> order;
        for (std::size_t i = g0; i < g1; ++i) order.push_back(static_cast<std::int32_t>(i));
        std::stable_sort(order.begin(), order.end(), [&](std::int32_t a, std::int32_t b) {
            const auto ja = joints_of(a), jb = joints_of(b);
            return std::lexicographical_compare(ja.first, ja.second, jb.first, jb.second);
        });
        const std::size_t T = out.tile;
        for (std::size_t first = 0; first < order.size(); first += T) {
            const std::size_t n = std::min(T, order.size() - first);
            std::vector<std::int32_t> uni;
            for (std::size_t l = 0; l < n; ++l) {
                const auto js = joints_of(order[first + l]);
                uni.insert(uni.end(), js.first, js.second);
            }
            std::sort(uni.begin(), uni.end());
            uni.erase(std::unique(uni.begin(), uni.end()), uni.end());
            const std::size_t base = out.tile_joint.size();
            out.tile_joint.insert(out.tile_joint.end(), uni.begin(), uni.end());
            out.tile_weight.resize(out.tile_joint.size() * T, 0.0f);
            for (std::size_t l = 0; l < T; ++l) {
                const std::int32_t v = l < n ? order[first + l] : -1;
                out.tile_vertex.push_back(v);
                if (v < 0) continue;
                for (std::uint32_t k = w.offsets[v]; k < w.offsets[v + 1]; ++k) {
                    const std::size_t e = static_cast<std::size_t>(
                        std::lower_bound(uni.begin(), uni.end(), w.joints[k]) - uni.begin());
                    out.tile_weight[(base + e) * T + l] = w.weights[k];
                }
            }
            out.tile_offset.push_back(static_cast<std::uint32_t>(out.tile_joint.size()));
        }
        out.tile_group.push_back(static_cast<std::uint32_t>(out.tile_offset.size() - 1));
    }
    out.positions.assign(positions, positions + 3 * out.num_vertices);
    out.normals.assign(normals, normals + 3 * out.num_vertices);
    // The tiles' bind pose in structure-of-arrays form: the tile kernel loads it, no gathers.
    {
        const std::size_t T = out.tile;
        const std::size_t tiles = out.tile_vertex.size() / T;
        out.tile_position.resize(tiles * 3 * T);
        out.tile_normal.resize(tiles * 3 * T);
        out.tile_slot.assign(out.num_vertices, 0);
        for (std::size_t t = 0; t < tiles; ++t)
            for (std::size_t l = 0; l < T; ++l) {
                const std::size_t i = static_cast<std::size_t>(std::max(out.tile_vertex[t * T + l], 0));
                if (out.tile_vertex[t * T + l] >= 0) out.tile_slot[i] = static_cast<std::uint32_t>(t * 3 * T + l);
                for (std::size_t c = 0; c < 3; ++c) {
                    out.tile_position[(t * 3 + c) * T + l] = positions[3 * i + c];
                    out.tile_normal[(t * 3 + c) * T + l] = normals[3 * i + c];
                }
            }
    }
    out.vertex_offset.assign(w.offsets.begin(), w.offsets.end());
    out.influences.resize(w.joints.size());
    out.lbs_influences.resize(w.joints.size());
    out.vertex_pivot.assign(out.num_vertices, 0);
    for (std::size_t i = 0; i < out.num_vertices; ++i) {
        float largest = -1.0f;
        for (std::uint32_t k = w.offsets[i]; k < w.offsets[i + 1]; ++k) {
            out.influences[k] = {w.joints[k], w.weights[k]};
            out.lbs_influences[k] = {static_cast<std::uint32_t>(w.joints[k]) * kRowBytes, w.weights[k]};
            if (w.weights[k] > largest) largest = w.weights[k], out.vertex_pivot[i] = w.joints[k];  // ties: lowest
        }
    }
    return out;
}

}  // namespace pyskin
