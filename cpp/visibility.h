// Visibility for bone heat (Baran and Popovic 2007): a bounding-volume hierarchy over a
// mesh's triangles and "does the segment from a to b cross the mesh" queries, plus the
// closest point on a segment. Plain C++, no Python.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include <glm/vec3.hpp>

#include "mesh.h"

namespace pyskin {

// The point of segment [a, b] closest to p: a + t (b - a) with t = clamp(dot(p - a, b - a) /
// |b - a|^2, 0, 1); a for a zero-length segment.
glm::dvec3 closest_point_on_segment(const glm::dvec3& p, const glm::dvec3& a, const glm::dvec3& b);

// A binary BVH over the triangles (axis-aligned boxes, split at the median centroid of the
// longest axis, up to 4 triangles a leaf). Geometry is kept in double.
class TriangleBvh {
public:
    TriangleBvh(const glm::vec3* vertices, std::size_t num_vertices, const Triangle* faces, std::size_t num_faces);

    // True when the closed segment [a, b] meets a triangle that does not have skip_vertex as a
    // corner (skip_vertex < 0 skips none). Hit rule (Moller-Trumbore): det = dot(e1, cross(d,
    // e2)) != 0 (so a zero-area triangle, or one in the segment's plane, is never hit),
    // u >= 0, v >= 0, u + v <= 1, 0 <= t <= 1, with d = b - a, e1 = v1 - v0, e2 = v2 - v0.
    bool segment_hits(const glm::dvec3& a, const glm::dvec3& b, std::int64_t skip_vertex) const;

    std::size_t num_faces() const { return faces_.size(); }

private:
    struct Node {
        glm::dvec3 lo, hi;
        std::uint32_t first;  // leaf: first index into order_; inner: index of the right child
        std::uint32_t count;  // triangles in a leaf; 0 for an inner node (left child = this + 1)
    };
    std::uint32_t build(std::uint32_t begin, std::uint32_t end, std::vector<glm::dvec3>& centroids);
    bool triangle_hit(std::uint32_t f, const glm::dvec3& a, const glm::dvec3& d, std::int64_t skip) const;

    std::vector<glm::dvec3> vertices_;
    std::vector<Triangle> faces_;
    std::vector<std::uint32_t> order_;  // triangle indices, leaves' ranges into it
    std::vector<Node> nodes_;
};

// Which (point, segment) pairs segment_visibility tests; the others get visible = kUntested.
// Bone heat needs only the nearest visible segments (and those tied with them), or only the
// nearest segments, so it need not test every pair.
enum class VisibilityQueries {
    All,           // every pair
    UntilVisible,  // a point's segments by increasing distance, up to (1 + tie) times the first visible one's
    Nearest,       // a point's segments within (1 + tie) times its nearest one's distance
};
constexpr std::uint8_t kUntested = 2;

// For every point p (P of them) and segment s (S of them): distance[p * S + s] = |p - c| with
// c the closest point of segment s to p, and visible[p * S + s] = 1 when the segment from p to
// c crosses no triangle (triangles with point_vertex[p] as a corner skipped; -1 skips none),
// 0 when it does, kUntested for the pairs `queries` leaves out (distances are always given).
// Runs the P points over `threads` threads (run_parallel); results do not depend on the number
// of threads.
void segment_visibility(const TriangleBvh& bvh, const glm::vec3* points, const std::int64_t* point_vertex,
                        std::size_t num_points, const glm::vec3* seg_a, const glm::vec3* seg_b,
                        std::size_t num_segments, int threads, std::uint8_t* visible, double* distance,
                        VisibilityQueries queries = VisibilityQueries::All, double tie = 1e-5);

}  // namespace pyskin
