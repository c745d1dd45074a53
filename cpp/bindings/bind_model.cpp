// Bindings for the model (model.h) and the three parsers: type conversion and docstrings
// only. pyskin/model.py checks every array before calling these; the checks here (and the
// core's own) only keep memory safe.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "conversions.h"
#include "cpu_features.h"
#include "mesh.h"
#include "model.h"
#include "skeleton.h"
#include "skinning.h"
#include "weights.h"

namespace py = pybind11;
using namespace pyskin::bind;
using pyskin::Model;

namespace {

using UIntArray = py::array_t<std::uint32_t, py::array::c_style>;

FloatArray offsets(const pyskin::Skeleton& skeleton) {
    const auto& rest = skeleton.rest_local();
    FloatArray out({static_cast<py::ssize_t>(rest.size()), py::ssize_t{3}});
    float* p = out.mutable_data();
    for (std::size_t j = 0; j < rest.size(); ++j)
        for (int k = 0; k < 3; ++k) p[3 * j + k] = rest[j][3][k];
    return out;
}

IntArray parents(const pyskin::Skeleton& skeleton) {
    const auto& par = skeleton.parents();
    IntArray out(static_cast<py::ssize_t>(par.size()));
    std::copy(par.begin(), par.end(), out.mutable_data());
    return out;
}

FloatArray vertices(const pyskin::Mesh& mesh) {
    return rows(reinterpret_cast<const float*>(mesh.vertices.data()), mesh.vertices.size(), 3);  // V may be 0
}

IntArray faces(const pyskin::Mesh& mesh) {
    const auto& f = mesh.faces;
    IntArray out({static_cast<py::ssize_t>(f.size()), py::ssize_t{3}});
    if (!f.empty()) std::memcpy(out.mutable_data(), f.data(), f.size() * sizeof(pyskin::Triangle));
    return out;
}

template <class T>
py::array_t<T> vector_array(const std::vector<T>& v) {
    py::array_t<T> out(static_cast<py::ssize_t>(v.size()));
    std::copy(v.begin(), v.end(), out.mutable_data());
    return out;
}

py::tuple weights_sparse(const pyskin::Weights& w) {
    return py::make_tuple(vector_array(w.offsets), vector_array(w.joints), vector_array(w.weights));
}

// (offsets (V+1,), joints (nnz,), weights (nnz,)) -> Weights over num_joints joints.
pyskin::Weights to_weights(const UIntArray& offsets, const IntArray& joints, const FloatArray& weights,
                           std::size_t num_joints) {
    require_shape(offsets, {-1}, "weight offsets");
    require_shape(joints, {-1}, "weight joints");
    require_shape(weights, {joints.shape(0)}, "weights");
    pyskin::Weights w;
    w.num_joints = num_joints;
    w.offsets.assign(offsets.data(), offsets.data() + offsets.shape(0));
    w.joints.assign(joints.data(), joints.data() + joints.shape(0));
    w.weights.assign(weights.data(), weights.data() + weights.shape(0));
    return w;
}

// (offsets (K+1,) uint32, vertices (nnz,) int32, dpositions (nnz, 3), dnormals (nnz, 3) float32) or
// None -> MorphTargets for num_vertices vertices.
pyskin::MorphTargets to_morph_targets(const py::object& value, std::size_t num_vertices) {
    pyskin::MorphTargets t;
    t.num_vertices = num_vertices;
    if (value.is_none()) return t;
    const py::tuple parts = value.cast<py::tuple>();
    if (parts.size() != 4) throw py::value_error("morph_targets: need (offsets, vertices, dpositions, dnormals)");
    const UIntArray offsets = parts[0].cast<UIntArray>();
    const IntArray vertex = parts[1].cast<IntArray>();
    const FloatArray dp = parts[2].cast<FloatArray>(), dn = parts[3].cast<FloatArray>();
    require_shape(offsets, {-1}, "morph offsets");
    require_shape(vertex, {-1}, "morph vertices");
    require_shape(dp, {vertex.shape(0), 3}, "morph dpositions");
    require_shape(dn, {vertex.shape(0), 3}, "morph dnormals");
    t.offsets.assign(offsets.data(), offsets.data() + offsets.shape(0));
    t.vertex.assign(vertex.data(), vertex.data() + vertex.shape(0));
    const auto* p = reinterpret_cast<const glm::vec3*>(dp.data());
    const auto* n = reinterpret_cast<const glm::vec3*>(dn.data());
    t.dposition.assign(p, p + vertex.shape(0));
    t.dnormal.assign(n, n + vertex.shape(0));
    return t;
}

py::tuple morph_targets(const Model& model) {
    const pyskin::MorphTargets& t = model.morph_targets();
    return py::make_tuple(vector_array(t.offsets), vector_array(t.vertex),
                          rows(reinterpret_cast<const float*>(t.dposition.data()), t.dposition.size(), 3),
                          rows(reinterpret_cast<const float*>(t.dnormal.data()), t.dnormal.size(), 3));
}

void set_morph_weights(Model& model, const FloatArray& weights) {
    require_shape(weights, {static_cast<py::ssize_t>(model.morph_targets().num_targets())}, "morph weights");
    model.set_morph_weights(weights.data());
}

// The constructor behind Model.from_arrays: arrays in, checked again in C++ (Model's constructor).
Model make_model(const IntArray& parents, const FloatArray& rest_local, const FloatArray& vertices,
                 const IntArray& faces, const UIntArray& weight_offsets, const IntArray& weight_joints,
                 const FloatArray& weights, std::size_t rows_renormalised, double max_row_error,
                 const py::object& inverse_bind, const py::object& columns, const py::object& morph_targets) {
    require_shape(parents, {-1}, "parents");
    const py::ssize_t J = parents.shape(0);
    require_shape(rest_local, {J, 4, 4}, "rest_local");
    std::vector<int> column_joints;
    if (!columns.is_none()) {
        const IntArray c = columns.cast<IntArray>();
        require_shape(c, {-1}, "columns");
        column_joints.assign(c.data(), c.data() + c.shape(0));
    }
    const py::ssize_t C = columns.is_none() ? J : static_cast<py::ssize_t>(column_joints.size());
    FloatArray ibm;
    std::vector<glm::mat4> inverse_bind_matrices;
    if (optional_array(inverse_bind, {C, 4, 4}, "inverse_bind", ibm)) inverse_bind_matrices = to_mat4s(ibm);
    require_shape(vertices, {-1, 3}, "vertices");
    require_shape(faces, {-1, 3}, "faces");
    pyskin::Mesh mesh;
    const auto* v = reinterpret_cast<const glm::vec3*>(vertices.data());
    mesh.vertices.assign(v, v + vertices.shape(0));
    const auto* f = reinterpret_cast<const pyskin::Triangle*>(faces.data());
    mesh.faces.assign(f, f + faces.shape(0));
    pyskin::Weights w = to_weights(weight_offsets, weight_joints, weights, static_cast<std::size_t>(C));
    pyskin::MorphTargets morphs = to_morph_targets(morph_targets, static_cast<std::size_t>(vertices.shape(0)));
    std::vector<int> par(parents.data(), parents.data() + J);
    std::vector<glm::mat4> rest = to_mat4s(rest_local);
    py::gil_scoped_release release;
    return Model(pyskin::Skeleton(std::move(par), std::move(rest), std::move(inverse_bind_matrices),
                                  std::move(column_joints)),
                 std::move(mesh),
                 std::move(w),
                 pyskin::WeightStats{rows_renormalised, max_row_error}, std::move(morphs));
}

py::tuple normalize_weights(const UIntArray& offsets, const IntArray& joints, const FloatArray& weights,
                            bool normalize) {
    pyskin::Weights w = to_weights(offsets, joints, weights, 0);
    const pyskin::WeightStats st = pyskin::normalize_weights(w, normalize);
    return py::make_tuple(vector_array(w.weights), st.rows_renormalised, st.max_row_error);
}

// The parsers, each returning arrays (the GIL is released while they read).
py::tuple load_skel(const std::string& path) {
    const pyskin::Skeleton s = [&] {
        py::gil_scoped_release release;
        return pyskin::load_skel(path);
    }();
    return py::make_tuple(offsets(s), parents(s));
}

py::tuple load_obj(const std::string& path) {
    const pyskin::Mesh m = [&] {
        py::gil_scoped_release release;
        return pyskin::load_obj(path);
    }();
    return py::make_tuple(vertices(m), faces(m));
}

py::tuple load_attach(const std::string& path, std::size_t num_joints, std::size_t num_vertices) {
    const pyskin::Weights w = [&] {
        py::gil_scoped_release release;
        return pyskin::load_attach(path, num_joints, num_vertices);
    }();
    return weights_sparse(w);
}

FloatArray pose(const Model& model) {
    return rows(&model.pose().rotations[0].x, model.num_joints(), 3);
}

FloatArray weights_dense(const Model& model) {
    FloatArray out({static_cast<py::ssize_t>(model.num_vertices()), static_cast<py::ssize_t>(model.weights().num_joints)});
    model.weights().to_dense(out.mutable_data());
    return out;
}

// (J, 3) Euler angles, float32 or float64. A float64 pose is rounded to float32 here
// (to_float32), saving the caller numpy's cast and the overflow warning it must silence (a
// microsecond of Model1's 30 us pose); a value beyond float32's range is refused as infinite.
template <class T>
void set_pose(Model& model, const py::array_t<T, py::array::c_style>& rotations) {
    require_shape(rotations, {static_cast<py::ssize_t>(model.num_joints()), 3}, "pose");
    if constexpr (std::is_same_v<T, float>) model.set_pose(rotations.data());
    else model.set_pose(to_float32(rotations, "pose").data());
}

void set_local_transforms(Model& model, const FloatArray& local) {
    require_shape(local, {static_cast<py::ssize_t>(model.num_joints()), 4, 4}, "local transforms");
    model.set_local_transforms(to_mat4s(local));
}

IntArray local_mask(const Model& model) {
    const auto& use = model.pose().use_local;
    IntArray out(static_cast<py::ssize_t>(model.num_joints()));
    for (std::size_t j = 0; j < model.num_joints(); ++j) out.mutable_data()[j] = use.empty() ? 0 : use[j];
    return out;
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
                py::object out_normals, py::object morph_weights) {
    const auto J = static_cast<py::ssize_t>(model.num_joints());
    const auto V = static_cast<py::ssize_t>(model.num_vertices());
    const bool local = poses.ndim() == 4;
    if (local)
        require_shape(poses, {-1, J, 4, 4}, "poses");
    else
        require_shape(poses, {-1, J, 3}, "poses");
    const py::ssize_t N = poses.shape(0);
    require_shape(out, {N, V, 3}, "out");
    FloatArray n;
    float* normals = optional_array(out_normals, {N, V, 3}, "out_normals", n) ? n.mutable_data() : nullptr;
    FloatArray mw;
    const bool morphed = optional_array(morph_weights,
                                        {N, static_cast<py::ssize_t>(model.morph_targets().num_targets())},
                                        "morph_weights", mw);
    const pyskin::Method m = pyskin::parse_method(method);
    const glm::vec3 root = model.pose().root_translation;
    const float* p = poses.data();
    float* o = out.mutable_data();
    py::gil_scoped_release release;
    pyskin::skin_batch(m, model.skeleton(), model.blend_layout(), p, static_cast<std::size_t>(N), root, o, normals,
                       threads, local ? pyskin::PoseKind::LocalTransforms : pyskin::PoseKind::EulerAngles,
                       &model.morph_targets(), morphed ? mw.data() : nullptr);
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
        .def(py::init(&make_model), py::arg("parents"), py::arg("rest_local"), py::arg("vertices"), py::arg("faces"),
             py::arg("weight_offsets"), py::arg("weight_joints"), py::arg("weights"), py::arg("rows_renormalised"),
             py::arg("max_row_error"), py::arg("inverse_bind") = py::none(), py::arg("columns") = py::none(),
             py::arg("morph_targets") = py::none(),
             "parents (J,) int32, rest_local (J, 4, 4) float32 row-major, vertices (V, 3) float32, faces (F, 3) "
             "int32, weights as CSR (offsets (V+1,) uint32, joints (nnz,) int32, weights (nnz,) float32), used as "
             "given; rows_renormalised and max_row_error describe them (normalize_weights); inverse_bind "
             "(C, 4, 4) float32 or None (the inverse of the rest pose's joint-to-world); columns (C,) int32, each "
             "weight column's joint, or None (one column per joint, C = J); morph_targets (offsets (K+1,) uint32, "
             "vertices (nnz,) int32, dpositions (nnz, 3), dnormals (nnz, 3) float32) or None.")
        .def_property_readonly("num_joints", &Model::num_joints)
        .def_property_readonly("num_vertices", &Model::num_vertices)
        .def_property_readonly("num_faces", &Model::num_faces)
        .def("parents", [](const Model& s) { return parents(s.skeleton()); })
        .def("offsets", [](const Model& s) { return offsets(s.skeleton()); })
        .def("rest_local", [](const Model& s) { return from_mat4s(s.skeleton().rest_local()); })
        .def("bind_vertices", [](const Model& s) { return vertices(s.mesh()); })
        .def("bind_normals", [](const Model& s) { return rows(reinterpret_cast<const float*>(s.bind_normals().data()), s.num_vertices(), 3); })
        .def("faces", [](const Model& s) { return faces(s.mesh()); })
        .def("weights_dense", &weights_dense)
        .def("weights_sparse", [](const Model& s) { return weights_sparse(s.weights()); },
             "(offsets (V+1,) uint32, joints (nnz,) int32, weights (nnz,) float32)")
        .def("max_influences", [](const Model& s) { return s.weights().max_influences(); })
        .def("rows_renormalised", [](const Model& s) { return s.weight_stats().rows_renormalised; })
        .def("max_row_error", [](const Model& s) { return s.weight_stats().max_row_error; })
        .def("pose", &pose)
        .def("root_translation", [](const Model& s) { return rows(&s.pose().root_translation.x, 1, 3); })
        .def("set_rotation", &Model::set_rotation, py::arg("j"), py::arg("rx"), py::arg("ry"), py::arg("rz"))
        .def("set_pose", &set_pose<float>, py::arg("rotations"))
        .def("set_pose", &set_pose<double>, py::arg("rotations"))
        .def("set_root_translation", [](Model& s, float x, float y, float z) { s.set_root_translation({x, y, z}); })
        .def("reset_pose", &Model::reset_pose)
        .def("set_local_transforms", &set_local_transforms, py::arg("local"),
             "(J, 4, 4) float32 row-major: every joint's posed local transform; Euler angles become 0.")
        .def("local_transforms", [](const Model& s) { return from_mat4s(s.local_transforms()); })
        .def("local_mask", &local_mask, "(J,) int32: 1 where the joint's posed local transform was given directly")
        .def("num_columns", [](const Model& s) { return s.skeleton().num_columns(); })
        .def("columns", [](const Model& s) { return vector_array(s.skeleton().columns()); },
             "(C,) int32: each weight column's joint")
        .def("column_inverse_bind", [](const Model& s) { return from_mat4s(s.skeleton().column_inverse_bind()); },
             "(C, 4, 4) float32: each weight column's inverse bind matrix")
        .def("explicit_inverse_bind", [](const Model& s) { return s.skeleton().explicit_inverse_bind(); })
        .def("joint_to_world", [](const Model& s) { return from_mat4s(s.joint_to_world()); })
        .def("bind_joint_to_world", [](const Model& s) { return from_mat4s(s.skeleton().bind_joint_to_world()); })
        .def("bind_world_to_joint", [](const Model& s) { return from_mat4s(s.skeleton().bind_world_to_joint()); })
        .def("num_morph_targets", [](const Model& s) { return s.morph_targets().num_targets(); })
        .def("morph_targets", &morph_targets, "(offsets (K+1,) uint32, vertices (nnz,) int32, dpositions, dnormals)")
        .def("morph_weights", [](const Model& s) { return vector_array(s.morph_weights()); })
        .def("set_morph_weights", &set_morph_weights, py::arg("weights"), "(K,) float32, finite")
        .def("skin", &skin, py::arg("method"), py::arg("out_positions"), py::arg("out_normals"), py::arg("threads"))
        .def("copy", [](const Model& s) { return Model(s); });
    m.def("normalize_weights", &normalize_weights, py::arg("offsets"), py::arg("joints"), py::arg("weights"),
          py::arg("normalize"),
          "(weights (nnz,) float32, rows_renormalised, max_row_error): the rows measured and, with normalize, "
          "divided by their sums.");
    m.def("load_skel", &load_skel, py::arg("path"), "(offsets (J, 3) float32, parents (J,) int32)");
    m.def("load_obj", &load_obj, py::arg("path"), "(vertices (V, 3) float32, faces (F, 3) int32)");
    m.def("load_attach", &load_attach, py::arg("path"), py::arg("num_joints"), py::arg("num_vertices"),
          "The raw rows as CSR: (offsets (V+1,) uint32, joints (nnz,) int32, weights (nnz,) float32).");
    m.def("skin_batch", &skin_batch, py::arg("model"), py::arg("poses"), py::arg("method"), py::arg("threads"),
          py::arg("out"), py::arg("out_normals"), py::arg("morph_weights") = py::none(),
          "morph_weights (N, K) float32 or None; poses (N, J, 3) float32 Euler angles or (N, J, 4, 4) float32 row-major local transforms.");
    m.def("save_obj", &save_obj, py::arg("path"), py::arg("vertices"), py::arg("faces"));
    m.def("kernel_build", &pyskin::kernel_build,
          "The widest SIMD build of the skinning kernels this process runs: 'avx512' (batches, 16 poses a "
          "register, and one-pose LBS; one-pose DQS runs the AVX2 build), 'avx2' or 'generic'. PYSKIN_SIMD=avx2 or generic, set "
          "before pyskin is imported, picks a narrower one.");
}
