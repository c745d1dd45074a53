// Bindings for smpl.h (SMPL-family bodies): type conversion and docstrings only.
// pyskin/smpl/ checks the file's arrays (loader.py) and the forward arguments (arguments.py)
// first; the shape checks here only keep memory safe.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstdint>
#include <stdexcept>

#include "conversions.h"
#include "smpl.h"

namespace py = pybind11;
using pyskin::bind::require_shape;

namespace {

using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;
using Int64Array = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>;
using FloatOut = py::array_t<float, py::array::c_style>;

pyskin::SmplBody make_body(const DoubleArray& v_template, const DoubleArray& dirs, const DoubleArray& posedirs,
                           const DoubleArray& regressor, const Int64Array& parents, const DoubleArray& weights) {
    require_shape(v_template, {-1, 3}, "v_template");
    const py::ssize_t V = v_template.shape(0);
    require_shape(parents, {-1}, "parents");
    const py::ssize_t J = parents.shape(0);
    require_shape(dirs, {V, 3, -1}, "dirs");
    require_shape(posedirs, {V, 3, J > 0 ? 9 * (J - 1) : 0}, "posedirs");
    require_shape(regressor, {J, V}, "J_regressor");
    require_shape(weights, {V, J}, "weights");
    try {
        py::gil_scoped_release release;
        return pyskin::SmplBody(static_cast<std::size_t>(V), static_cast<std::size_t>(J),
                                static_cast<std::size_t>(dirs.shape(2)), v_template.data(), dirs.data(),
                                posedirs.data(), regressor.data(), parents.data(), weights.data());
    } catch (const std::invalid_argument& e) {
        throw py::value_error(e.what());
    }
}

py::tuple forward(const pyskin::SmplBody& body, const DoubleArray& coeffs, const DoubleArray& pose,
                  const DoubleArray& transl, int threads) {
    const auto V = static_cast<py::ssize_t>(body.num_vertices()), J = static_cast<py::ssize_t>(body.num_joints());
    require_shape(coeffs, {-1, static_cast<py::ssize_t>(body.num_coefficients())}, "coefficients");
    const py::ssize_t N = coeffs.shape(0);
    require_shape(pose, {N, J, 3}, "pose");
    require_shape(transl, {N, 3}, "transl");
    FloatOut vertices({N, V, py::ssize_t{3}}), joints({N, J, py::ssize_t{3}});
    float* pv = vertices.mutable_data();
    float* pj = joints.mutable_data();
    {
        py::gil_scoped_release release;
        body.forward(static_cast<std::size_t>(N), coeffs.data(), pose.data(), transl.data(), pv, pj, threads);
    }
    return py::make_tuple(vertices, joints);
}

py::dict vjp(const pyskin::SmplBody& body, const DoubleArray& coeffs, const DoubleArray& pose,
             const DoubleArray& transl, const py::array_t<float, py::array::c_style>& grad_vertices,
             const py::object& grad_joints, int threads) {
    const auto V = static_cast<py::ssize_t>(body.num_vertices()), J = static_cast<py::ssize_t>(body.num_joints());
    const auto C = static_cast<py::ssize_t>(body.num_coefficients());
    require_shape(coeffs, {-1, C}, "coefficients");
    const py::ssize_t N = coeffs.shape(0);
    require_shape(pose, {N, J, 3}, "pose");
    require_shape(transl, {N, 3}, "transl");
    require_shape(grad_vertices, {N, V, 3}, "grad_vertices");
    pyskin::bind::FloatArray gj;
    const bool have_gj = pyskin::bind::optional_array(grad_joints, {N, J, 3}, "grad_joints", gj);
    py::array_t<double> g_coeffs({N, C}), g_pose({N, J, py::ssize_t{3}}), g_transl({N, py::ssize_t{3}});
    double* pc = g_coeffs.mutable_data();
    double* pp = g_pose.mutable_data();
    double* pt = g_transl.mutable_data();
    const float* pgj = have_gj ? gj.data() : nullptr;
    {
        py::gil_scoped_release release;
        body.vjp(static_cast<std::size_t>(N), coeffs.data(), pose.data(), transl.data(), grad_vertices.data(), pgj,
                 pc, pp, pt, threads);
    }
    py::dict out;
    out["coefficients"] = g_coeffs;
    out["pose"] = g_pose;
    out["transl"] = g_transl;
    return out;
}

}  // namespace

void bind_smpl(py::module_& m) {
    py::class_<pyskin::SmplBody>(m, "SmplBody", "An SMPL-family body's arrays laid out for the forward pass.")
        .def(py::init(&make_body), py::arg("v_template"), py::arg("dirs"), py::arg("posedirs"),
             py::arg("J_regressor"), py::arg("parents"), py::arg("weights"),
             "v_template (V, 3), dirs (V, 3, C) (shape, then expression), posedirs (V, 3, 9 (J - 1)),\n"
             "J_regressor (J, V), parents (J,) int64 (parents[0] = -1), weights (V, J); float64.")
        .def_property_readonly("num_vertices", &pyskin::SmplBody::num_vertices)
        .def_property_readonly("num_joints", &pyskin::SmplBody::num_joints)
        .def_property_readonly("num_coefficients", &pyskin::SmplBody::num_coefficients)
        .def("forward", &forward, py::arg("coefficients"), py::arg("pose"), py::arg("transl"), py::arg("threads") = 0,
             "coefficients (N, C), pose (N, J, 3) axis-angle radians, transl (N, 3), float64 ->\n"
             "(vertices (N, V, 3), joints (N, J, 3)) float32; the GIL released, threads <= 0: one per core.")
        .def("vjp", &vjp, py::arg("coefficients"), py::arg("pose"), py::arg("transl"), py::arg("grad_vertices"),
             py::arg("grad_joints") = py::none(), py::arg("threads") = 0,
             "The vector-Jacobian product of forward: grad_vertices (N, V, 3), grad_joints (N, J, 3) or None\n"
             "(float32) -> {'coefficients' (N, C), 'pose' (N, J, 3), 'transl' (N, 3)} float64.");
}
