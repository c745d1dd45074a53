// Software rasterizer: a z-buffered triangle renderer with no OpenGL and no Python.
//
// Conventions (see docs/conventions.md):
//  * Matrices act on column vectors (p' = M p); `view` maps world to eye space (camera looks
//    down -z, y up) and `proj` maps eye space to OpenGL clip space (NDC cube [-1, 1]^3).
//  * Image rows run top to bottom: row 0 is the TOP of the picture (NDC y = +1).
//    Pixel (x, y) is sampled at its centre (x + 0.5, y + 0.5).
//  * Colours are linear RGB floats in [0, 1]; the framebuffer stores RGBA8.
//
// Triangles are rasterised with integer half-space (edge) functions at 1/16 pixel
// precision and the top-left fill rule, so two triangles that share an edge never both
// cover a pixel and leave no gap. Each triangle is clipped against the near plane and a
// guard band in homogeneous clip space; the far plane is handled by the depth test.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include <glm/glm.hpp>

namespace pyskin {

// How a triangle's colour is computed.
enum class Shading : std::uint8_t {
    Flat,    // one colour per face, lit with the face normal
    Smooth,  // lit per vertex with the vertex normals, colours interpolated (Gouraud)
};

// Lighting and surface options for draw_mesh. Light directions are in EYE space and point
// from the surface TOWARD the light, so the lights move with the camera (a studio rig).
struct RenderSettings {
    Shading shading = Shading::Smooth;
    bool wireframe = false;         // draw the triangle edges over the surface
    bool cull_back_faces = false;   // skip faces that are clockwise in NDC (CCW = front, as in GL)
    glm::vec3 base_color{0.80f, 0.74f, 0.66f};  // used when no per-vertex colours are given
    glm::vec3 wire_color{0.08f, 0.08f, 0.10f};
    float wire_width = 0.75f;       // pixels from each edge; shared edges look ~2x as wide
    glm::vec3 key_direction{-0.45f, 0.65f, 0.62f};
    glm::vec3 key_color{0.78f, 0.76f, 0.72f};
    glm::vec3 fill_direction{0.70f, -0.05f, 0.45f};
    glm::vec3 fill_color{0.24f, 0.27f, 0.33f};
    glm::vec3 ambient{0.20f, 0.20f, 0.22f};
    float specular = 0.22f;         // strength of the key light's Blinn-Phong highlight; 0 = off
    float shininess = 40.0f;        // Blinn-Phong exponent
};

// How draw_skeleton draws joints and bones (the MIT 6.837 way: a sphere per joint and a box
// per bone). Sizes are world units; render.py scales them with the model (see render.py).
struct SkeletonStyle {
    float joint_radius = 0.025f;
    float bone_width = 0.025f;      // edge of the bone box's square cross-section
    // Per joint, overriding the two sizes above when not empty (then J entries each):
    // joint_radii[j] for joint j's sphere, bone_widths[j] for the box of the bone from j's
    // parent to j (render.py sizes them from the bones' lengths, see skeleton_sizes).
    std::vector<float> joint_radii;
    std::vector<float> bone_widths;
    glm::vec3 joint_color{0.93f, 0.78f, 0.22f};
    glm::vec3 bone_color{0.55f, 0.68f, 0.90f};
    glm::vec3 selected_color{0.95f, 0.22f, 0.20f};
    int selected_joint = -1;        // -1: nothing highlighted
    bool on_top = true;             // clear the depth buffer first, so the mesh never hides it
};

// An RGBA8 colour buffer and a float depth buffer of the same size.
class Framebuffer {
public:
    Framebuffer() = default;
    Framebuffer(int width, int height);

    // Changes the size; keeps the storage (no allocation) when the size is unchanged.
    // Throws std::invalid_argument for a negative size. The contents are undefined afterwards.
    void resize(int width, int height);

    int width() const { return width_; }
    int height() const { return height_; }
    std::size_t num_pixels() const { return static_cast<std::size_t>(width_) * height_; }

    // Fills the colour with a vertical gradient from `top` (row 0) to `bottom` (last row),
    // alpha 255, and resets the depth to 1 (the far plane).
    void clear(const glm::vec3& top, const glm::vec3& bottom);
    void clear_depth();

    // Packed RGBA8, one uint32 per pixel, R in the lowest byte (so the bytes in memory are
    // R, G, B, A), rows top to bottom.
    const std::uint32_t* color() const { return color_.data(); }
    std::uint32_t* color() { return color_.data(); }
    // NDC depth in [-1, 1] per pixel; 1 where nothing was drawn.
    const float* depth() const { return depth_.data(); }
    float* depth() { return depth_.data(); }

    // Copies the colour into `out`: width*height*4 bytes, R G B A, rows top to bottom.
    void read_rgba8(std::uint8_t* out) const;
    // Same as read_rgba8 but as floats in [0, 1] (width*height*4 floats), the layout of a
    // Dear PyGui raw texture in mvFormat_Float_rgba.
    void read_rgba_f32(float* out) const;

private:
    int width_ = 0;
    int height_ = 0;
    std::vector<std::uint32_t> color_;
    std::vector<float> depth_;
};

namespace detail {
// A vertex on the rasterizer's fixed-point grid: 1/16 pixel, x right, y down; NDC depth.
struct FixedVertex {
    std::int32_t x, y;
    float z;
};

// A piece of a clipped triangle, ready to fill: positive winding, the colours of the side it
// shows (0..255), (u/w, v/w, 1/w) per vertex, and which edges are original ones (wireframe).
struct Piece {
    FixedVertex v[3];
    std::int64_t area2;
    glm::vec3 c[3];
    glm::vec3 q[3];
    unsigned mask;
};

// What the setup of one chunk of faces sends to each tile, in face order: per tile, the faces
// of the front pass (a face index, or kPieceBit | an index into `pieces`) and of the back pass.
struct BinChunk {
    std::vector<std::vector<std::uint32_t>> front;
    std::vector<std::vector<std::uint32_t>> back;
    std::vector<Piece> pieces;
};
}  // namespace detail

// How texture coordinates outside [0, 1] map onto the image (glTF sampler wrapS / wrapT).
enum class TextureWrap { Repeat, ClampToEdge, MirroredRepeat };

// A borrowed RGBA8 image: width*height*4 bytes, R G B A, rows top to bottom (row 0 is the
// top of the image, glTF's v = 0), and how it is sampled (glTF's sampler: wrap per axis, and
// bilinear or, with nearest, the nearest texel: magFilter NEAREST).
struct TextureRGBA8 {
    const std::uint8_t* texels = nullptr;
    int width = 0;
    int height = 0;
    TextureWrap wrap_s = TextureWrap::Repeat;  // along u (x)
    TextureWrap wrap_t = TextureWrap::Repeat;  // along v (y)
    bool nearest = false;
};

// Borrowed pointers to a triangle mesh (all arrays C-contiguous).
//
// Base colour (glTF metallic-roughness baseColor, see docs/conventions.md "Texturing"): the
// albedo is colors[i] if given, else white when textured, else settings.base_color; it is
// multiplied by base_color_factor (rgb; alpha is ignored, surfaces are opaque) and lit as
// before. With a texture, each pixel's lit colour is then multiplied by the texture sampled
// at the pixel's (u, v): bilinear (or nearest), wrapped per axis as the texture says (REPEAT
// by default, CLAMP_TO_EDGE, MIRRORED_REPEAT, glTF's sampler), texel bytes / 255 used as they
// are (no sRGB decode), u, v interpolated perspective-correctly. u runs right, v DOWN the
// image (glTF: (0, 0) is the top-left corner of the image).
struct MeshArrays {
    const float* positions = nullptr;  // (V, 3) world positions
    const float* normals = nullptr;    // (V, 3) world normals, or null (then shaded flat)
    const float* colors = nullptr;     // (V, 3) RGB in [0, 1], or null (then base_color)
    const std::int32_t* faces = nullptr;  // (F, 3) vertex indices in [0, V)
    const float* texcoords = nullptr;  // (V, 2) (u, v), or null (then untextured)
    TextureRGBA8 texture;              // texels null: untextured (texcoords then unused)
    glm::vec4 base_color_factor{1.0f};
    std::size_t num_vertices = 0;
    std::size_t num_faces = 0;
};

// Draws into a Framebuffer. Holds scratch buffers that only grow, so drawing the same
// mesh again allocates nothing.
//
// Threads: a draw of at least min_parallel_faces() faces (4096; PYSKIN_RASTER_MIN_PARALLEL_FACES
// overrides it, read once) runs its vertex stage, its triangle setup (chunks of faces binned
// into 64x64-pixel tiles) and its tiles on the pool of parallel.h; each pixel still sees its
// triangles in face order, so the picture is the same bits on any number of threads.
class Rasterizer {
public:
    // Threads for a draw: 0 (the default) for one per idle core (parallel.h, idle_cores), else
    // exactly that many.
    int threads() const { return threads_; }
    void set_threads(int threads) { threads_ = threads < 0 ? 0 : threads; }

    // Draws a triangle mesh with the z-buffer. Throws std::invalid_argument if a face
    // index is outside [0, V), or for a texture without texcoords or with a size < 1
    // (nothing is drawn then).
    void draw_mesh(Framebuffer& fb, const MeshArrays& mesh, const glm::mat4& view,
                   const glm::mat4& proj, const RenderSettings& settings);

    // Draws joint spheres and bone boxes. `joint_to_world` holds J matrices (GLM
    // column-major); `parents[j]` is the parent of joint j (-1 for the root). The box of the
    // bone from joint j to its parent p is built in p's frame: the unit cube [-0.5, 0.5]^3 is
    // translated by 0.5 along z, scaled to (w, w, L), rotated so that z points at j, and
    // placed with T_p (L = distance from p to j, w = bone_width). A zero-length bone draws
    // no box. Throws std::invalid_argument for a parent index outside [-1, J).
    // Lighting comes from `settings` (its colours and shading mode are ignored).
    void draw_skeleton(Framebuffer& fb, const glm::mat4* joint_to_world,
                       const std::int32_t* parents, std::size_t num_joints,
                       const glm::mat4& view, const glm::mat4& proj,
                       const SkeletonStyle& style, const RenderSettings& settings);

private:
    // Shared pipeline: transform, light, clip and rasterise.
    // texcoords/texture/factor as in MeshArrays (null/none for the skeleton).
    void draw_triangles(Framebuffer& fb, const float* positions, const float* normals,
                        const float* colors, const std::int32_t* faces,
                        std::size_t num_vertices, std::size_t num_faces,
                        const glm::mat4& model, const glm::mat4& view, const glm::mat4& proj,
                        const RenderSettings& settings, const float* texcoords,
                        const TextureRGBA8& texture, const glm::vec3& factor);

    // Per-vertex scratch (grown, never shrunk): clip and eye positions, the fixed-point
    // screen position (valid where the outcode is 0), the clip outcode, and the colours of the
    // front and back side (0..255 scale; the albedo for flat shading).
    std::vector<glm::vec4> clip_;
    std::vector<glm::vec3> eye_;
    std::vector<detail::FixedVertex> fixed_;
    std::vector<std::uint8_t> outcode_;
    std::vector<glm::vec3> front_;
    std::vector<glm::vec3> back_;
    std::vector<glm::vec3> unit_normal_;     // eye-space unit normals (smooth shading)
    std::unique_ptr<std::atomic<std::uint8_t>[]> needed_;  // smooth: 1 if a drawn face uses the vertex
    std::vector<glm::vec3> uvq_;             // textured: (u/w, v/w, 1/w) where the outcode is 0
    std::vector<glm::vec3> flat_;            // flat: each drawn face's colour (0..255 scale)
    std::vector<detail::BinChunk> chunks_;   // per chunk of faces: its tile lists
    int threads_ = 0;
};

}  // namespace pyskin
