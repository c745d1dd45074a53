// The pyskin._core extension: one bind_* function per concept, and the translation of the
// core's ParseError into pyskin.ParseError and of its RangeError into pyskin._checks.RangeError.
#include <pybind11/pybind11.h>

#include "parse_error.h"
#include "skeleton.h"

namespace py = pybind11;

void bind_matrix_stack(py::module_& m);
void bind_model(py::module_& m);
void bind_raster(py::module_& m);
void bind_smpl(py::module_& m);
void bind_visibility(py::module_& m);

PYBIND11_MODULE(_core, m) {
    m.doc() = "pyskin's C++ core (GLM). Use the `pyskin` package; this module is private.";
    py::register_exception_translator([](std::exception_ptr p) {
        try {
            if (p) std::rethrow_exception(p);
        } catch (const pyskin::ParseError& e) {
            py::object cls = py::module_::import("pyskin.errors").attr("ParseError");
            py::object line = e.line() ? py::object(py::int_(e.line())) : py::object(py::none());
            py::object err = cls(e.path(), line, e.reason());
            PyErr_SetObject(cls.ptr(), err.ptr());
        } catch (const pyskin::RangeError& e) {  // named by pyskin.Model, which knows the joints' names
            py::object cls = py::module_::import("pyskin._checks").attr("RangeError");
            const auto& c = e.check;
            py::object err = cls(c.joint, static_cast<int>(c.problem), c.value, c.pose);
            PyErr_SetObject(cls.ptr(), err.ptr());
        }
    });
    bind_matrix_stack(m);
    bind_model(m);
    bind_raster(m);
    bind_smpl(m);
    bind_visibility(m);
}
