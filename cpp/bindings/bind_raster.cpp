// Bindings for the software rasterizer (raster.h): type conversion and docstrings only.
// pyskin/render.py checks dtypes and shapes before calling these; the checks here only keep
// memory safe.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <array>
#include <string>
#include <vector>

#include "conversions.h"
#include "raster.h"

namespace py = pybind11;
using pyskin::bind::FloatArray;
using pyskin::bind::IntArray;
using pyskin::bind::optional_array;
using pyskin::bind::require_shape;
using pyskin::bind::to_mat4s;

namespace {

using UInt8Array = py::array_t<std::uint8_t, py::array::c_style>;
using Color = std::array<float, 3>;

glm::vec3 to_vec3(const Color& c) { return glm::vec3(c[0], c[1], c[2]); }
Color from_vec3(const glm::vec3& v) { return Color{v.x, v.y, v.z}; }

// A read/write property that shows a glm::vec3 member as an (r, g, b) tuple.
template <class Class, class T>
void def_vec3(Class& cls, const char* name, glm::vec3 T::*member, const char* doc) {
    cls.def_property(
        name, [member](const T& self) { return from_vec3(self.*member); },
        [member](T& self, const Color& c) { self.*member = to_vec3(c); }, doc);
}

// The output buffer must be writeable, C-contiguous and hold exactly width*height*4 items.
template <class Array>
void require_frame(const Array& out, const pyskin::Framebuffer& fb, const char* what) {
    const auto n = static_cast<py::ssize_t>(fb.num_pixels() * 4);
    if (out.size() != n || !out.writeable()) {
        throw py::value_error(std::string(what) + " has shape " + pyskin::bind::shape_of(out) +
                              "; it must be writeable with " + std::to_string(fb.height()) + "*" +
                              std::to_string(fb.width()) + "*4 items");
    }
}

// A glTF sampler wrap code as the core's enum (type conversion only).
pyskin::TextureWrap to_wrap(int code, const char* what) {
    switch (code) {
        case 10497: return pyskin::TextureWrap::Repeat;
        case 33071: return pyskin::TextureWrap::ClampToEdge;
        case 33648: return pyskin::TextureWrap::MirroredRepeat;
        default:
            throw py::value_error(std::string(what) + " must be 10497 (REPEAT), 33071 (CLAMP_TO_EDGE) or 33648 "
                                  "(MIRRORED_REPEAT), got " + std::to_string(code));
    }
}

}  // namespace

void bind_raster(py::module_& m) {
    py::enum_<pyskin::Shading>(m, "Shading", "How triangle colours are computed.")
        .value("FLAT", pyskin::Shading::Flat, "one colour per face, lit with the face normal")
        .value("SMOOTH", pyskin::Shading::Smooth,
               "lit per vertex with the vertex normals and interpolated (Gouraud)");

    auto settings = py::class_<pyskin::RenderSettings>(
        m, "RenderSettings",
        "Surface and lighting options for Rasterizer.draw_mesh. Colours are (r, g, b) in [0, 1]; "
        "light directions are in eye space and point toward the light (they follow the camera).");
    settings.def(py::init<>())
        .def_readwrite("shading", &pyskin::RenderSettings::shading, "Shading.FLAT or Shading.SMOOTH")
        .def_readwrite("wireframe", &pyskin::RenderSettings::wireframe,
                       "draw triangle edges over the surface")
        .def_readwrite("cull_back_faces", &pyskin::RenderSettings::cull_back_faces,
                       "skip faces that show their back (clockwise in NDC)")
        .def_readwrite("wire_width", &pyskin::RenderSettings::wire_width,
                       "wire half-width in pixels")
        .def_readwrite("specular", &pyskin::RenderSettings::specular,
                       "key light highlight strength (0 = none)")
        .def_readwrite("shininess", &pyskin::RenderSettings::shininess, "Blinn-Phong exponent");
    def_vec3(settings, "base_color", &pyskin::RenderSettings::base_color,
             "surface colour when no per-vertex colours are given");
    def_vec3(settings, "wire_color", &pyskin::RenderSettings::wire_color, "wireframe colour");
    def_vec3(settings, "key_direction", &pyskin::RenderSettings::key_direction, "eye space");
    def_vec3(settings, "key_color", &pyskin::RenderSettings::key_color, "key light colour");
    def_vec3(settings, "fill_direction", &pyskin::RenderSettings::fill_direction, "eye space");
    def_vec3(settings, "fill_color", &pyskin::RenderSettings::fill_color, "fill light colour");
    def_vec3(settings, "ambient", &pyskin::RenderSettings::ambient, "ambient light colour");

    auto style = py::class_<pyskin::SkeletonStyle>(
        m, "SkeletonStyle",
        "How Rasterizer.draw_skeleton draws joints (spheres) and bones (boxes); sizes in world units.");
    style.def(py::init<>())
        .def_readwrite("joint_radius", &pyskin::SkeletonStyle::joint_radius)
        .def_readwrite("bone_width", &pyskin::SkeletonStyle::bone_width,
                       "edge of the bone box's square cross-section")
        .def_readwrite("joint_radii", &pyskin::SkeletonStyle::joint_radii,
                       "per-joint sphere radii (J floats), or empty for joint_radius")
        .def_readwrite("bone_widths", &pyskin::SkeletonStyle::bone_widths,
                       "per-joint widths of the bone from the joint's parent (J floats), or empty for bone_width")
        .def_readwrite("selected_joint", &pyskin::SkeletonStyle::selected_joint,
                       "joint drawn larger in selected_color; -1 for none")
        .def_readwrite("on_top", &pyskin::SkeletonStyle::on_top,
                       "clear the depth buffer first so the mesh never hides the skeleton");
    def_vec3(style, "joint_color", &pyskin::SkeletonStyle::joint_color, "joint sphere colour");
    def_vec3(style, "bone_color", &pyskin::SkeletonStyle::bone_color, "bone box colour");
    def_vec3(style, "selected_color", &pyskin::SkeletonStyle::selected_color,
             "colour of the selected joint");

    py::class_<pyskin::Framebuffer>(
        m, "Framebuffer",
        "An RGBA8 colour buffer and a float32 depth buffer (NDC z, 1 = far). Row 0 is the top.")
        .def(py::init<int, int>(), py::arg("width"), py::arg("height"))
        .def("resize", &pyskin::Framebuffer::resize, py::arg("width"), py::arg("height"),
             "Change the size (no allocation when unchanged); the contents are undefined after.")
        .def_property_readonly("width", &pyskin::Framebuffer::width)
        .def_property_readonly("height", &pyskin::Framebuffer::height)
        .def(
            "clear",
            [](pyskin::Framebuffer& fb, const Color& top, const Color& bottom) {
                fb.clear(to_vec3(top), to_vec3(bottom));
            },
            py::arg("top"), py::arg("bottom"),
            "Fill with a vertical gradient (row 0 = top colour) and reset the depth to 1.")
        .def("clear_depth", &pyskin::Framebuffer::clear_depth, "Reset the depth to 1 (far).")
        .def(
            "read_rgba8",
            [](const pyskin::Framebuffer& fb, UInt8Array out) {
                require_frame(out, fb, "out");
                fb.read_rgba8(out.mutable_data());
            },
            py::arg("out").noconvert(), "Copy the colour into a uint8 array of H*W*4 items (H, W, 4).")
        .def(
            "read_rgba_f32",
            [](const pyskin::Framebuffer& fb, FloatArray out) {
                require_frame(out, fb, "out");
                fb.read_rgba_f32(out.mutable_data());
            },
            py::arg("out").noconvert(),
            "Copy the colour as float32 in [0, 1] into an array of H*W*4 items (a Dear PyGui "
            "mvFormat_Float_rgba raw texture buffer).")
        .def(
            "read_depth",
            [](const pyskin::Framebuffer& fb, FloatArray out) {
                if (out.size() != static_cast<py::ssize_t>(fb.num_pixels()) || !out.writeable()) {
                    throw py::value_error("out has shape " + pyskin::bind::shape_of(out) +
                                          "; it must be writeable with H*W items");
                }
                std::copy_n(fb.depth(), fb.num_pixels(), out.mutable_data());
            },
            py::arg("out").noconvert(), "Copy the depth (NDC z, 1 = empty) into H*W float32.");

    py::class_<pyskin::Rasterizer>(
        m, "Rasterizer",
        "Draws meshes and skeletons into a Framebuffer. Keeps scratch buffers between calls.")
        .def(py::init<>())
        .def_property("threads", &pyskin::Rasterizer::threads, &pyskin::Rasterizer::set_threads,
                      "threads for a draw of >= 4096 faces: 0 (default) one per idle core, else exactly "
                      "that many; the picture is the same bits for any count")
        .def(
            "draw_mesh",
            [](pyskin::Rasterizer& r, pyskin::Framebuffer& fb, FloatArray positions, IntArray faces,
               const py::object& normals, const py::object& colors,
               const py::array_t<double, py::array::c_style>& view,
               const py::array_t<double, py::array::c_style>& proj,
               const pyskin::RenderSettings& settings, const py::object& texcoords,
               const py::object& texture, const std::array<float, 4>& factor, int wrap_s, int wrap_t,
               bool nearest) {
                require_shape(positions, {-1, 3}, "positions");
                require_shape(faces, {-1, 3}, "faces");
                const py::ssize_t V = positions.shape(0);
                FloatArray keep_normals, keep_colors;
                pyskin::MeshArrays mesh;
                mesh.positions = positions.data();
                mesh.normals = optional_array(normals, {V, 3}, "normals", keep_normals) ? keep_normals.data() : nullptr;
                mesh.colors = optional_array(colors, {V, 3}, "colors", keep_colors) ? keep_colors.data() : nullptr;
                mesh.faces = faces.data();
                FloatArray keep_texcoords;
                mesh.texcoords = optional_array(texcoords, {V, 2}, "texcoords", keep_texcoords) ? keep_texcoords.data() : nullptr;
                UInt8Array keep_texture;
                if (!texture.is_none()) {
                    keep_texture = texture.cast<UInt8Array>();
                    require_shape(keep_texture, {-1, -1, 4}, "texture");
                    mesh.texture.texels = keep_texture.data();
                    mesh.texture.height = static_cast<int>(keep_texture.shape(0));
                    mesh.texture.width = static_cast<int>(keep_texture.shape(1));
                    mesh.texture.wrap_s = to_wrap(wrap_s, "wrap_s");
                    mesh.texture.wrap_t = to_wrap(wrap_t, "wrap_t");
                    mesh.texture.nearest = nearest;
                }
                mesh.base_color_factor = glm::vec4(factor[0], factor[1], factor[2], factor[3]);
                mesh.num_vertices = static_cast<std::size_t>(V);
                mesh.num_faces = static_cast<std::size_t>(faces.shape(0));
                const glm::mat4 v = pyskin::bind::to_mat4(view), p = pyskin::bind::to_mat4(proj);
                py::gil_scoped_release release;
                r.draw_mesh(fb, mesh, v, p, settings);
            },
            py::arg("fb"), py::arg("positions"), py::arg("faces"), py::arg("normals"),
            py::arg("colors"), py::arg("view"), py::arg("proj"), py::arg("settings"),
            py::arg("texcoords") = py::none(), py::arg("texture") = py::none(),
            py::arg("base_color_factor") = std::array<float, 4>{1.0f, 1.0f, 1.0f, 1.0f},
            py::arg("wrap_s") = 10497, py::arg("wrap_t") = 10497, py::arg("nearest") = false,
            "Draw a mesh: positions (V, 3) float32, faces (F, 3) int32, normals (V, 3) float32 or "
            "None (flat), colors (V, 3) float32 in [0, 1] or None, view and proj (4, 4) row-major, "
            "texcoords (V, 2) float32 (u right, v down the image) or None, texture (H, W, 4) uint8 "
            "RGBA (row 0 = v 0) or None, base_color_factor (r, g, b, a) multiplying the albedo "
            "(alpha unused), wrap_s / wrap_t the glTF sampler's codes (10497 REPEAT, 33071 "
            "CLAMP_TO_EDGE, 33648 MIRRORED_REPEAT), nearest: the nearest texel instead of bilinear. "
            "A texture without texcoords raises ValueError.")
        .def(
            "draw_skeleton",
            [](pyskin::Rasterizer& r, pyskin::Framebuffer& fb, FloatArray joint_to_world,
               IntArray parents, const py::array_t<double, py::array::c_style>& view,
               const py::array_t<double, py::array::c_style>& proj,
               const pyskin::SkeletonStyle& style, const pyskin::RenderSettings& settings) {
                require_shape(parents, {-1}, "parents");
                const py::ssize_t J = parents.shape(0);
                require_shape(joint_to_world, {J, 4, 4}, "joint_to_world");
                const std::vector<glm::mat4> T = to_mat4s(joint_to_world);
                const glm::mat4 v = pyskin::bind::to_mat4(view), p = pyskin::bind::to_mat4(proj);
                py::gil_scoped_release release;
                r.draw_skeleton(fb, T.data(), parents.data(), T.size(), v, p, style, settings);
            },
            py::arg("fb"), py::arg("joint_to_world"), py::arg("parents"), py::arg("view"),
            py::arg("proj"), py::arg("style"), py::arg("settings"),
            "Draw joint spheres and bone boxes: joint_to_world (J, 4, 4) float32 row-major, "
            "parents (J,) int32. Lighting comes from settings.");
}
