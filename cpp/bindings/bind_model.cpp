#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "conversions.h"
#include "mesh.h"
#include "model.h"
#include "skinning.h"

namespace py = pybind11;
using namespace pyskin::bind;
using pyskin::Model;

namespace {

FloatArray offsets(const Model& model) {
    const auto& rest = model.skeleton().rest_local();
    FloatArray out({static_cast<py::ssize_t>(rest.size()), py::ssize_t{3}});
    float* p = out.mutable_data();
    for (std::size_t j = 0; j < rest.size(); ++j)
        for (int k = 0; k < 3; ++k) p[3 * j + k] = rest[j][3][k];
    return out;
}

py::array_t<std::int32_t> parents(const Model& model) {
    const auto& par = model.skeleton().parents();
    py::array_t<std::int32_t> out(static_cast<py::ssize_t>(par.size()));
    std::copy(par.begin(), par.end(), out.mutable_data());
    return out;
}

IntArray faces(const Model& model) {
    const auto& f = model.mesh().faces;
    IntArray out({static_cast<py::ssize_t>(f.size()), py::ssize_t{3}});
    if (!f.empty()) std::memcpy(out.mutable_data(), f.data(), f.size() * sizeof(pyskin::Triangle));
    return out;
}

FloatArray pose(const Model& model) {
    return rows(&model.pose().rotations[0].x, model.num_joints(), 3);
}

FloatArray weights_dense(const Model& model) {
    FloatArray out({static_cast<py::ssize_t>(model.num_vertices()), static_cast<py::ssize_t>(model.num_joints())});
    model.weights().to_dense(out.mutable_data());
    return out;
}

py::tuple weights_sparse(const Model& model) {
    const auto& w = model.weights();
    py::array_t<std::uint32_t> off(static_cast<py::ssize_t>(w.offsets.size()));
    std::copy(w.offsets.begin(), w.offsets.end(), off.mutable_data());
    py::array_t<std::int32_t> jt(static_cast<py::ssize_t>(w.joints.size()));
    std::copy(w.joints.begin(), w.joints.end(), jt.mutable_data());
    py::array_t<float> wt(static_cast<py::ssize_t>(w.weights.size()));
    std::copy(w.weights.begin(), w.weights.end(), wt.mutable_data());
    return py::make_tuple(off, jt, wt);
}

void set_pose(Model& model, const FloatArray& rotations) {
    require_shape(rotations, {static_cast<py::ssize_t>(model.num_joints()), 3}, "pose");
    model.set_pose(rotations.data());
}

void skin(const Model& model, const std::string& method, FloatArray out_positions, py::object out_normals, int threads) {
    const auto V = static_cast<py::ssize_t>(model.num_vertices());
    require_shape(out_positions, {V, 3}, "out");
    FloatArray n;
    float* normals = optional_array(out_normals, {V, 3}, "out_normals", n) ? n.mutable_data() : nullptr;
    // The GIL stays held: the model's pose cache is shared, and one pose takes ~0.1 ms.
    model.skin(pyskin::parse_method(method), out_positions.mutable_data(), normals, threads);
}

void skin_batch(const Model& model, const FloatArray& poses, const std::string& method, int threads, FloatArray out,
                py::object out_normals) {
    const auto J = static_cast<py::ssize_t>(model.num_joints());
    const auto V = static_cast<py::ssize_t>(model.num_vertices());
    require_shape(poses, {-1, J, 3}, "poses");
    const py::ssize_t N = poses.shape(0);
    require_shape(out, {N, V, 3}, "out");
    FloatArray n;
    float* normals = optional_array(out_normals, {N, V, 3}, "out_normals", n) ? n.mutable_data() : nullptr;
    const pyskin::Method m = pyskin::parse_method(method);
    const glm::vec3 root = model.pose().root_translation;
    const float* p = poses.data();
    float* o = out.mutable_data();
    py::gil_scoped_release release;
    pyskin::skin_batch(m, model.skeleton(), model.blend_layout(), p, static_cast<std::size_t>(N), root, o, normals,
                       threads);
}

Model load_model(const std::string& skel, const std::string& obj, const std::string& attach, bool normalize) {
    py::gil_scoped_release release;
    return pyskin::load_model(skel, obj, attach, normalize);
}

void save_obj(const std::string& path, const FloatArray& vertices, const IntArray& faces) {
    require_shape(vertices, {-1, 3}, "vertices");
    require_shape(faces, {-1, 3}, "faces");
    const auto* v = reinterpret_cast<const glm::vec3*>(vertices.data());
    const auto* f = reinterpret_cast<const pyskin::Triangle*>(faces.data());
    const std::size_t nv = vertices.shape(0), nf = faces.shape(0);
    py::gil_scoped_release release;
    pyskin::save_obj(path, v, nv, f, nf);
}

}  // namespace

void bind_model(py::module_& m) {
    py::class_<Model>(m, "Model", "Skeleton + bind mesh + weights + current pose (use pyskin.Model).")
        .def_property_readonly("num_joints", &Model::num_joints)
        .def_property_readonly("num_vertices", &Model::num_vertices)
        .def_property_readonly("num_faces", &Model::num_faces)
        .def("parents", &parents)
        .def("offsets", &offsets)
        .def("bind_vertices", [](const Model& s) { return rows(&s.mesh().vertices[0].x, s.num_vertices(), 3); })
        .def("bind_normals", [](const Model& s) { return rows(&s.bind_normals()[0].x, s.num_vertices(), 3); })
        .def("faces", &faces)
        .def("weights_dense", &weights_dense)
        .def("weights_sparse", &weights_sparse, "(offsets (V+1,) uint32, joints (nnz,) int32, weights (nnz,) float32)")
        .def("max_influences", [](const Model& s) { return s.weights().max_influences(); })
        .def("rows_renormalised", [](const Model& s) { return s.weight_stats().rows_renormalised; })
        .def("max_row_error", [](const Model& s) { return s.weight_stats().max_row_error; })
        .def("pose", &pose)
        .def("root_translation", [](const Model& s) { return rows(&s.pose().root_translation.x, 1, 3); })
        .def("set_rotation", &Model::set_rotation, py::arg("j"), py::arg("rx"), py::arg("ry"), py::arg("rz"))
        .def("set_pose", &set_pose, py::arg("rotations"))
        .def("set_root_translation", [](Model& s, float x, float y, float z) { s.set_root_translation({x, y, z}); })
        .def("reset_pose", &Model::reset_pose)
        .def("joint_to_world", [](const Model& s) { return from_mat4s(s.joint_to_world()); })
        .def("bind_joint_to_world", [](const Model& s) { return from_mat4s(s.skeleton().bind_joint_to_world()); })
        .def("bind_world_to_joint", [](const Model& s) { return from_mat4s(s.skeleton().bind_world_to_joint()); })
        .def("skin", &skin, py::arg("method"), py::arg("out_positions"), py::arg("out_normals"), py::arg("threads"))
        .def("copy", [](const Model& s) { return Model(s); });
    m.def("load_model", &load_model, py::arg("skel"), py::arg("obj"), py::arg("attach"), py::arg("normalize"));
    m.def("skin_batch", &skin_batch, py::arg("model"), py::arg("poses"), py::arg("method"), py::arg("threads"),
          py::arg("out"), py::arg("out_normals"));
    m.def("save_obj", &save_obj, py::arg("path"), py::arg("vertices"), py::arg("faces"));
}
