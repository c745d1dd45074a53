#include "morph.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace pyskin {

namespace {
[[noreturn]] void invalid(const std::string& what) { throw std::invalid_argument("morph targets: " + what); }

bool finite(const glm::vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
}  // namespace

void check_morph_targets(const MorphTargets& t, std::size_t num_vertices) {
    if (t.offsets.empty() || t.offsets.front() != 0 || t.offsets.back() != t.vertex.size())
        invalid("the offsets do not span the entries");
    if (t.dposition.size() != t.vertex.size() || t.dnormal.size() != t.vertex.size())
        invalid("need one position and one normal delta per entry");
    if (t.num_vertices != num_vertices) invalid("the targets are for another number of vertices");
    for (std::size_t k = 0; k + 1 < t.offsets.size(); ++k) {
        if (t.offsets[k] > t.offsets[k + 1]) invalid("the offsets decrease");
        for (std::uint32_t e = t.offsets[k]; e < t.offsets[k + 1]; ++e) {
            if (t.vertex[e] < 0 || static_cast<std::size_t>(t.vertex[e]) >= num_vertices)
                invalid("target " + std::to_string(k) + ": a vertex is out of range");
            if (e > t.offsets[k] && t.vertex[e] <= t.vertex[e - 1])
                invalid("target " + std::to_string(k) + ": the vertices are not ascending");
            if (!finite(t.dposition[e]) || !finite(t.dnormal[e]))
                invalid("target " + std::to_string(k) + ": a delta is not finite");
        }
    }
}

bool any_weight(const float* weights, std::size_t K) {
    for (std::size_t k = 0; k < K; ++k)
        if (weights[k] != 0.0f) return true;
    return false;
}

bool morph_layout(const BlendLayout& bind, const MorphTargets& t, const float* previous, const float* weights,
                  BlendLayout& morphed) {
    const std::size_t K = t.num_targets();
    float* P = morphed.positions.data();
    float* N = morphed.normals.data();
    const float* P0 = bind.positions.data();
    const float* N0 = bind.normals.data();
    // Back to the bind pose: every vertex an active target (before or now) moves.
    for (std::size_t k = 0; k < K; ++k) {
        if (!(previous && previous[k] != 0.0f) && weights[k] == 0.0f) continue;
        for (std::uint32_t e = t.offsets[k]; e < t.offsets[k + 1]; ++e) {
            const std::size_t i = static_cast<std::size_t>(t.vertex[e]);
            for (int c = 0; c < 3; ++c) P[3 * i + c] = P0[3 * i + c], N[3 * i + c] = N0[3 * i + c];
        }
    }
    // Then the active targets in order: v = v_bind + w_0 d_0 + w_1 d_1 + ... (float32, left to right).
    for (std::size_t k = 0; k < K; ++k) {
        const float w = weights[k];
        if (w == 0.0f) continue;
        for (std::uint32_t e = t.offsets[k]; e < t.offsets[k + 1]; ++e) {
            const std::size_t i = static_cast<std::size_t>(t.vertex[e]);
            const glm::vec3 dp = t.dposition[e], dn = t.dnormal[e];
            P[3 * i] += w * dp.x, P[3 * i + 1] += w * dp.y, P[3 * i + 2] += w * dp.z;
            N[3 * i] += w * dn.x, N[3 * i + 1] += w * dn.y, N[3 * i + 2] += w * dn.z;
        }
    }
    // The LBS tiles' copies of the same vertices (structure of arrays, BlendLayout::tile_slot).
    const std::size_t T = morphed.tile;
    bool finite = true;
    for (std::size_t k = 0; k < K; ++k) {
        if (!(previous && previous[k] != 0.0f) && weights[k] == 0.0f) continue;
        for (std::uint32_t e = t.offsets[k]; e < t.offsets[k + 1]; ++e) {
            const std::size_t i = static_cast<std::size_t>(t.vertex[e]);
            const std::size_t slot = morphed.tile_slot[i];
            for (std::size_t c = 0; c < 3; ++c) {
                morphed.tile_position[slot + c * T] = P[3 * i + c];
                morphed.tile_normal[slot + c * T] = N[3 * i + c];
                finite = finite && std::isfinite(P[3 * i + c]) && std::isfinite(N[3 * i + c]);
            }
        }
    }
    return finite;
}

}  // namespace pyskin
