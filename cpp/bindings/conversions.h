// Type conversions between numpy arrays and the core's GLM types. The only place that knows
// GLM is column-major while pyskin's arrays are row-major.
#pragma once
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include <glm/mat4x4.hpp>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

namespace pyskin::bind {

namespace py = pybind11;
using FloatArray = py::array_t<float, py::array::c_style>;
using IntArray = py::array_t<std::int32_t, py::array::c_style>;

inline std::string shape_of(const py::array& a) {
    std::string s = "(";
    for (py::ssize_t d = 0; d < a.ndim(); ++d) s += (d ? ", " : "") + std::to_string(a.shape(d));
    return s + (a.ndim() == 1 ? ",)" : ")");
}

// Raises ValueError unless a has exactly this shape (-1 = any size).
inline void require_shape(const py::array& a, std::vector<py::ssize_t> shape, const char* what) {
    bool ok = a.ndim() == static_cast<py::ssize_t>(shape.size());
    for (std::size_t d = 0; ok && d < shape.size(); ++d) ok = shape[d] < 0 || a.shape(d) == shape[d];
    if (!ok) throw py::value_error(std::string(what) + " has shape " + shape_of(a) + ", which is not the expected one");
}

// An optional float32 array argument: false for None, else ``keep`` holds it, checked to
// have this shape (ValueError otherwise), and the caller takes data() or mutable_data().
inline bool optional_array(const py::object& obj, std::vector<py::ssize_t> shape, const char* what, FloatArray& keep) {
    if (obj.is_none()) return false;
    keep = obj.cast<FloatArray>();
    require_shape(keep, std::move(shape), what);
    return true;
}

// A float64 array's values rounded to float32 (to nearest, ties to even, as numpy's cast), in
// order; ValueError naming `what` for a value beyond float32's range, or NaN.
inline std::vector<float> to_float32(const py::array_t<double, py::array::c_style>& a, const char* what) {
    std::vector<float> out(static_cast<std::size_t>(a.size()));
    const double* p = a.data();
    for (std::size_t i = 0; i < out.size(); ++i) {
        if (!(std::fabs(p[i]) <= std::numeric_limits<float>::max()))
            throw py::value_error(std::string(what) + " must hold finite float32 values");
        out[i] = static_cast<float>(p[i]);
    }
    return out;
}

inline glm::mat4 to_mat4(const py::array_t<double, py::array::c_style>& a) {
    require_shape(a, {4, 4}, "matrix");
    auto r = a.unchecked<2>();
    glm::mat4 m;
    for (int row = 0; row < 4; ++row)
        for (int col = 0; col < 4; ++col) m[col][row] = static_cast<float>(r(row, col));
    return m;
}

// (J, 4, 4) row-major -> J GLM matrices.
inline std::vector<glm::mat4> to_mat4s(const FloatArray& a) {
    require_shape(a, {-1, 4, 4}, "transforms");
    std::vector<glm::mat4> out(static_cast<std::size_t>(a.shape(0)));
    const float* p = a.data();
    for (std::size_t j = 0; j < out.size(); ++j)
        for (int row = 0; row < 4; ++row)
            for (int col = 0; col < 4; ++col) out[j][col][row] = p[16 * j + 4 * row + col];
    return out;
}

inline void write_mat4(const glm::mat4& m, float* out) {
    for (int row = 0; row < 4; ++row)
        for (int col = 0; col < 4; ++col) out[row * 4 + col] = m[col][row];
}

inline FloatArray from_mat4(const glm::mat4& m) {
    FloatArray out({4, 4});
    write_mat4(m, out.mutable_data());
    return out;
}

inline FloatArray from_mat4s(const std::vector<glm::mat4>& ms) {
    FloatArray out({static_cast<py::ssize_t>(ms.size()), py::ssize_t{4}, py::ssize_t{4}});
    float* p = out.mutable_data();
    for (std::size_t j = 0; j < ms.size(); ++j) write_mat4(ms[j], p + 16 * j);
    return out;
}

// Copies n rows of k floats (vec3 arrays and the like) into a new (n, k) array.
template <class T>
FloatArray rows(const T* data, std::size_t n, std::size_t k) {
    FloatArray out({static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(k)});
    if (n * k) std::memcpy(out.mutable_data(), data, n * k * sizeof(float));  // data may be null when n is 0
    return out;
}

}  // namespace pyskin::bind
