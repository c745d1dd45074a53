#include "visibility.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <glm/geometric.hpp>

#include "parallel.h"

namespace pyskin {

glm::dvec3 closest_point_on_segment(const glm::dvec3& p, const glm::dvec3& a, const glm::dvec3& b) {
    const glm::dvec3 ab = b - a;
    const double len2 = glm::dot(ab, ab);
    if (!(len2 > 0.0)) return a;
    const double t = std::clamp(glm::dot(p - a, ab) / len2, 0.0, 1.0);
    return a + t * ab;
}

namespace {
constexpr std::uint32_t kLeafSize = 4;

// Slab test of the segment a + t d, t in [0, 1], against the box [lo, hi] (inv = 1 / d,
// infinite on an axis where d is 0).
bool segment_meets_box(const glm::dvec3& a, const glm::dvec3& inv, const glm::dvec3& lo, const glm::dvec3& hi) {
    double t0 = 0.0, t1 = 1.0;
    for (int k = 0; k < 3; ++k) {
        double n = (lo[k] - a[k]) * inv[k];
        double f = (hi[k] - a[k]) * inv[k];
        if (std::isnan(n) || std::isnan(f)) {  // d[k] == 0 and a on a face of the slab: inside
            if (a[k] < lo[k] || a[k] > hi[k]) return false;
            continue;
        }
        if (n > f) std::swap(n, f);
        t0 = std::max(t0, n);
        t1 = std::min(t1, f);
        if (t0 > t1) return false;
    }
    return true;
}
}  // namespace

TriangleBvh::TriangleBvh(const glm::vec3* vertices, std::size_t num_vertices, const Triangle* faces,
                         std::size_t num_faces)
    : vertices_(vertices, vertices + num_vertices), faces_(faces, faces + num_faces) {
    for (const Triangle& t : faces_)
        for (int c = 0; c < 3; ++c)
            if (t.v[c] < 0 || static_cast<std::size_t>(t.v[c]) >= num_vertices)
                throw std::invalid_argument("faces index a vertex out of range");
    if (faces_.size() >= 0xffffffffu) throw std::invalid_argument("too many faces for the BVH");
    order_.resize(faces_.size());
    std::vector<glm::dvec3> centroids(faces_.size());
    for (std::uint32_t f = 0; f < faces_.size(); ++f) {
        order_[f] = f;
        const Triangle& t = faces_[f];
        centroids[f] = (vertices_[t.v[0]] + vertices_[t.v[1]] + vertices_[t.v[2]]) / 3.0;
    }
    nodes_.reserve(2 * faces_.size() / kLeafSize + 2);
    if (!faces_.empty()) build(0, static_cast<std::uint32_t>(faces_.size()), centroids);
}

std::uint32_t TriangleBvh::build(std::uint32_t begin, std::uint32_t end, std::vector<glm::dvec3>& centroids) {
    const auto index = static_cast<std::uint32_t>(nodes_.size());
    nodes_.push_back(Node{});
    glm::dvec3 lo(INFINITY), hi(-INFINITY), clo(INFINITY), chi(-INFINITY);
    for (std::uint32_t i = begin; i < end; ++i) {
        const Triangle& t = faces_[order_[i]];
        for (int c = 0; c < 3; ++c) {
            lo = glm::min(lo, vertices_[t.v[c]]);
            hi = glm::max(hi, vertices_[t.v[c]]);
        }
        clo = glm::min(clo, centroids[order_[i]]);
        chi = glm::max(chi, centroids[order_[i]]);
    }
    nodes_[index].lo = lo;
    nodes_[index].hi = hi;
    const glm::dvec3 ext = chi - clo;
    const int axis = ext.x >= ext.y && ext.x >= ext.z ? 0 : (ext.y >= ext.z ? 1 : 2);
    if (end - begin <= kLeafSize || !(ext[axis] > 0.0)) {
        nodes_[index].first = begin;
        nodes_[index].count = end - begin;
        return index;
    }
    const std::uint32_t mid = begin + (end - begin) / 2;
    std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end,
                     [&](std::uint32_t x, std::uint32_t y) { return centroids[x][axis] < centroids[y][axis]; });
    build(begin, mid, centroids);
    const std::uint32_t right = build(mid, end, centroids);
    nodes_[index].first = right;
    nodes_[index].count = 0;
    return index;
}

bool TriangleBvh::triangle_hit(std::uint32_t f, const glm::dvec3& a, const glm::dvec3& d, std::int64_t skip) const {
    const Triangle& t = faces_[f];
    if (t.v[0] == skip || t.v[1] == skip || t.v[2] == skip) return false;
    const glm::dvec3& v0 = vertices_[t.v[0]];
    const glm::dvec3 e1 = vertices_[t.v[1]] - v0;
    const glm::dvec3 e2 = vertices_[t.v[2]] - v0;
    const glm::dvec3 pv = glm::cross(d, e2);
    const double det = glm::dot(e1, pv);
    if (det == 0.0) return false;
    const double inv = 1.0 / det;
    const glm::dvec3 s = a - v0;
    const double u = glm::dot(s, pv) * inv;
    if (u < 0.0 || u > 1.0) return false;
    const glm::dvec3 q = glm::cross(s, e1);
    const double v = glm::dot(d, q) * inv;
    if (v < 0.0 || u + v > 1.0) return false;
    const double tt = glm::dot(e2, q) * inv;
    return tt >= 0.0 && tt <= 1.0;
}

bool TriangleBvh::segment_hits(const glm::dvec3& a, const glm::dvec3& b, std::int64_t skip_vertex) const {
    if (nodes_.empty()) return false;
    const glm::dvec3 d = b - a;
    const glm::dvec3 inv(1.0 / d.x, 1.0 / d.y, 1.0 / d.z);
    std::uint32_t stack[64];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
        const Node& n = nodes_[stack[--top]];
        if (!segment_meets_box(a, inv, n.lo, n.hi)) continue;
        if (n.count > 0) {
            for (std::uint32_t i = n.first; i < n.first + n.count; ++i)
                if (triangle_hit(order_[i], a, d, skip_vertex)) return true;
        } else {
            // Median splits keep the depth near log2(F / 4): 64 levels hold any 32-bit count.
            const auto self = static_cast<std::uint32_t>(&n - nodes_.data());
            stack[top++] = n.first;
            stack[top++] = self + 1;
        }
    }
    return false;
}

void segment_visibility(const TriangleBvh& bvh, const glm::vec3* points, const std::int64_t* point_vertex,
                        std::size_t num_points, const glm::vec3* seg_a, const glm::vec3* seg_b,
                        std::size_t num_segments, int threads, std::uint8_t* visible, double* distance,
                        VisibilityQueries queries, double tie) {
    constexpr std::size_t kBlock = 64;
    const std::size_t blocks = (num_points + kBlock - 1) / kBlock;
    run_parallel(blocks, resolve_threads(threads), [&](std::size_t block, int) {
        std::vector<std::size_t> order(num_segments);
        std::vector<glm::dvec3> closest(num_segments);
        const std::size_t end = std::min(num_points, (block + 1) * kBlock);
        for (std::size_t p = block * kBlock; p < end; ++p) {
            const glm::dvec3 x(points[p]);
            double* dist = distance + p * num_segments;
            std::uint8_t* vis = visible + p * num_segments;
            for (std::size_t s = 0; s < num_segments; ++s) {
                closest[s] = closest_point_on_segment(x, glm::dvec3(seg_a[s]), glm::dvec3(seg_b[s]));
                dist[s] = glm::length(x - closest[s]);
                order[s] = s;
            }
            if (queries == VisibilityQueries::All) {
                for (std::size_t s = 0; s < num_segments; ++s)
                    vis[s] = bvh.segment_hits(x, closest[s], point_vertex[p]) ? 0 : 1;
                continue;
            }
            // By increasing distance (equal ones by index), so what is tested does not depend on
            // the sort's stability.
            std::sort(order.begin(), order.end(),
                      [&](std::size_t i, std::size_t j) { return dist[i] < dist[j] || (dist[i] == dist[j] && i < j); });
            double limit = queries == VisibilityQueries::Nearest && num_segments ? dist[order[0]] * (1.0 + tie)
                                                                                 : INFINITY;
            for (std::size_t k = 0; k < num_segments; ++k) {
                const std::size_t s = order[k];
                if (dist[s] > limit) {
                    vis[s] = kUntested;
                    continue;
                }
                vis[s] = bvh.segment_hits(x, closest[s], point_vertex[p]) ? 0 : 1;
                if (vis[s] && limit == INFINITY) limit = dist[s] * (1.0 + tie);
            }
        }
    });
}

}  // namespace pyskin
