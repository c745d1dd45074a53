// Bindings for visibility.h (the BVH and segment queries of bone heat): type conversion and
// docstrings only. pyskin/autoweights checks dtypes and shapes first; the checks here only
// keep memory safe.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstdint>
#include <stdexcept>

#include "conversions.h"
#include "visibility.h"

namespace py = pybind11;
using pyskin::bind::FloatArray;
using pyskin::bind::IntArray;
using pyskin::bind::require_shape;

namespace {

using Int64Array = py::array_t<std::int64_t, py::array::c_style>;
using DoubleArray = py::array_t<double, py::array::c_style>;
using UInt8Array = py::array_t<std::uint8_t, py::array::c_style>;

const glm::vec3* vec3s(const FloatArray& a) { return reinterpret_cast<const glm::vec3*>(a.data()); }

pyskin::TriangleBvh make_bvh(const FloatArray& vertices, const IntArray& faces) {
    require_shape(vertices, {-1, 3}, "vertices");
    require_shape(faces, {-1, 3}, "faces");
    const auto* f = reinterpret_cast<const pyskin::Triangle*>(faces.data());
    try {
        py::gil_scoped_release release;
        return pyskin::TriangleBvh(vec3s(vertices), static_cast<std::size_t>(vertices.shape(0)), f,
                                   static_cast<std::size_t>(faces.shape(0)));
    } catch (const std::invalid_argument& e) {
        throw py::value_error(e.what());
    }
}

UInt8Array segment_hits(const pyskin::TriangleBvh& bvh, const FloatArray& a, const FloatArray& b,
                        const Int64Array& skip) {
    require_shape(a, {-1, 3}, "a");
    const py::ssize_t n = a.shape(0);
    require_shape(b, {n, 3}, "b");
    require_shape(skip, {n}, "skip_vertex");
    UInt8Array out(n);
    const auto* pa = vec3s(a);
    const auto* pb = vec3s(b);
    const std::int64_t* ps = skip.data();
    std::uint8_t* po = out.mutable_data();
    {
        py::gil_scoped_release release;
        for (py::ssize_t i = 0; i < n; ++i)
            po[i] = bvh.segment_hits(glm::dvec3(pa[i]), glm::dvec3(pb[i]), ps[i]) ? 1 : 0;
    }
    return out;
}

py::tuple segment_visibility(const pyskin::TriangleBvh& bvh, const FloatArray& points, const Int64Array& point_vertex,
                             const FloatArray& seg_a, const FloatArray& seg_b, int threads,
                             pyskin::VisibilityQueries queries, double tie) {
    require_shape(points, {-1, 3}, "points");
    const py::ssize_t P = points.shape(0);
    require_shape(point_vertex, {P}, "point_vertex");
    require_shape(seg_a, {-1, 3}, "seg_a");
    const py::ssize_t S = seg_a.shape(0);
    require_shape(seg_b, {S, 3}, "seg_b");
    UInt8Array visible({P, S});
    DoubleArray distance({P, S});
    std::uint8_t* pv = visible.mutable_data();
    double* pd = distance.mutable_data();
    {
        py::gil_scoped_release release;
        pyskin::segment_visibility(bvh, vec3s(points), point_vertex.data(), static_cast<std::size_t>(P),
                                   vec3s(seg_a), vec3s(seg_b), static_cast<std::size_t>(S), threads, pv, pd,
                                   queries, tie);
    }
    return py::make_tuple(visible, distance);
}

DoubleArray closest_point_on_segment(const DoubleArray& p, const DoubleArray& a, const DoubleArray& b) {
    require_shape(p, {-1, 3}, "points");
    const py::ssize_t n = p.shape(0);
    require_shape(a, {n, 3}, "a");
    require_shape(b, {n, 3}, "b");
    DoubleArray out({n, py::ssize_t{3}});
    const auto* pp = reinterpret_cast<const glm::dvec3*>(p.data());
    const auto* pa = reinterpret_cast<const glm::dvec3*>(a.data());
    const auto* pb = reinterpret_cast<const glm::dvec3*>(b.data());
    auto* po = reinterpret_cast<glm::dvec3*>(out.mutable_data());
    for (py::ssize_t i = 0; i < n; ++i) po[i] = pyskin::closest_point_on_segment(pp[i], pa[i], pb[i]);
    return out;
}

}  // namespace

void bind_visibility(py::module_& m) {
    py::class_<pyskin::TriangleBvh>(m, "TriangleBvh",
                                    "A bounding-volume hierarchy over a mesh's triangles (geometry kept in double).")
        .def(py::init(&make_bvh), py::arg("vertices"), py::arg("faces"),
             "vertices (V, 3) float32, faces (F, 3) int32 in [0, V) (ValueError otherwise).")
        .def_property_readonly("num_faces", &pyskin::TriangleBvh::num_faces)
        .def("segment_hits", &segment_hits, py::arg("a"), py::arg("b"), py::arg("skip_vertex"),
             "a, b (N, 3) float32, skip_vertex (N,) int64 -> (N,) uint8: 1 where the closed segment [a, b] meets "
             "a triangle without skip_vertex as a corner (-1 skips none). Zero-area triangles and those in the "
             "segment's plane are never hit.");
    py::enum_<pyskin::VisibilityQueries>(m, "VisibilityQueries", "Which (point, segment) pairs are tested.")
        .value("ALL", pyskin::VisibilityQueries::All, "every pair")
        .value("UNTIL_VISIBLE", pyskin::VisibilityQueries::UntilVisible,
               "by increasing distance, up to (1 + tie) times the first visible one's")
        .value("NEAREST", pyskin::VisibilityQueries::Nearest, "within (1 + tie) times the nearest one's distance");
    m.attr("UNTESTED") = py::int_(pyskin::kUntested);
    m.def("segment_visibility", &segment_visibility, py::arg("bvh"), py::arg("points"), py::arg("point_vertex"),
          py::arg("seg_a"), py::arg("seg_b"), py::arg("threads") = 0,
          py::arg("queries") = pyskin::VisibilityQueries::All, py::arg("tie") = 1e-5,
          "points (P, 3) float32, point_vertex (P,) int64, seg_a/seg_b (S, 3) float32 -> (visible (P, S) uint8, "
          "distance (P, S) float64): the distance from each point to its closest point on each segment, and 1 "
          "where the segment from the point to that closest point crosses no triangle (those with "
          "point_vertex as a corner skipped), 0 where it does, UNTESTED for pairs `queries` leaves out. GIL "
          "released; threads <= 0: one per core.");
    m.def("closest_point_on_segment", &closest_point_on_segment, py::arg("points"), py::arg("a"), py::arg("b"),
          "points, a, b (N, 3) float64 -> (N, 3) float64: a + t (b - a), t = clamp(dot(p - a, b - a) / |b - a|^2, "
          "0, 1); a for a zero-length segment.");
}
