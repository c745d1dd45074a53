#include <pybind11/pybind11.h>

#include "conversions.h"
#include "matrix_stack.h"

namespace py = pybind11;
using namespace pyskin::bind;

void bind_matrix_stack(py::module_& m) {
    py::class_<pyskin::MatrixStack>(m, "MatrixStack",
                                    "Matrix stack of 4x4 transforms; starts holding the identity.")
        .def(py::init<>())
        .def("push", [](pyskin::MatrixStack& s, const py::array_t<double, py::array::c_style | py::array::forcecast>& a) {
            s.push(to_mat4(a));
        }, py::arg("m"), "Push top @ m; m is (4, 4).")
        .def("pop", &pyskin::MatrixStack::pop, "Remove the top; IndexError at the base identity.")
        .def("top", [](const pyskin::MatrixStack& s) { return from_mat4(s.top()); }, "The top as (4, 4) float32.")
        .def("clear", &pyskin::MatrixStack::clear, "Back to the identity alone.")
        .def("__len__", &pyskin::MatrixStack::size, "Number of matrices held, the base identity included.");
}
