// Software rasterizer; see raster.h for the conventions.
#include "raster.h"
#include "parallel.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <limits>
#include <cstdint>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>
#include <type_traits>

namespace pyskin {

namespace {

constexpr int kSubpixelBits = 4;                 // 1/16 pixel vertex precision
constexpr int kSubpixel = 1 << kSubpixelBits;
constexpr float kGuardBandPixels = 8192.0f;      // keeps fixed-point edge products in int64

// Outcode bits: which clip planes a vertex is outside of.
enum ClipBit : std::uint8_t {
    kNear = 1u << 0,
    kRight = 1u << 1,
    kLeft = 1u << 2,
    kTop = 1u << 3,
    kBottom = 1u << 4,
};
constexpr int kNumClipPlanes = 5;

// Parallel drawing: tiles of kTileSize^2 pixels, setup in chunks of kChunkFaces faces (the
// cut does not depend on the thread count), vertices in blocks of kVertexBlock.
constexpr int kTileSize = 64;
constexpr std::size_t kChunkFaces = 8192;
constexpr std::size_t kVertexBlock = 8192;
constexpr std::uint32_t kPieceBit = 0x80000000u;  // a tile list entry that is a clipped piece
constexpr std::size_t kDefaultMinParallelFaces = 4096;
constexpr float kDepthSlack = 1e-5f;  // coarse depth test: far more than the interpolation's rounding
constexpr std::int64_t kScanWidth = 8;  // rows of a fill narrower than this are scanned, not solved

std::size_t min_parallel_faces() {
    static const std::size_t value = [] {
        const char* v = std::getenv("PYSKIN_RASTER_MIN_PARALLEL_FACES");
        char* end = nullptr;
        const unsigned long long n = v ? std::strtoull(v, &end, 10) : 0;
        return v && end != v && *end == '\0' ? static_cast<std::size_t>(n) : kDefaultMinParallelFaces;
    }();
    return value;
}

// Edge mask bits, named by the vertex OPPOSITE the edge (bit 0 = edge v1-v2, ...).
constexpr unsigned kAllEdges = 0x7u;

using detail::BinChunk;
using detail::FixedVertex;
using detail::Piece;

// A vertex during clipping: homogeneous clip position and the colours of both sides.
struct ClipVertex {
    glm::vec4 clip;
    glm::vec3 front;
    glm::vec3 back;
    glm::vec2 uv;  // texcoords (0 when untextured); linear in clip space, so clipping lerps them
};

// Sampling of an RGBA8 texture whose row 0 is v = 0, as glTF's sampler says: bilinear (or
// the nearest texel), each axis wrapped REPEAT, CLAMP_TO_EDGE or MIRRORED_REPEAT. Texel i covers
// [i / n, (i + 1) / n] with its centre at (i + 0.5) / n. Returns RGB in [0, 1] (the bytes /
// 255; alpha is not used). Non-finite coordinates sample texel 0.
struct Sampler {
    const std::uint8_t* texels;
    int width, height;
    TextureWrap wrap_s, wrap_t;
    bool nearest;

    // A texel index of any integer, wrapped into [0, n). Inside the image (nearly every
    // sample) it is the index itself: no division on the way.
    static int wrap(long long i, int n, TextureWrap mode) {
        if (i >= 0 && i < n) return static_cast<int>(i);
        if (mode == TextureWrap::Repeat && i >= -n && i < 2LL * n) {  // one image away: REPEAT's t is in [0, 1]
            return static_cast<int>(i < 0 ? i + n : i - n);
        }
        switch (mode) {
            case TextureWrap::ClampToEdge:
                return static_cast<int>(i < 0 ? 0 : (i >= n ? n - 1 : i));
            case TextureWrap::MirroredRepeat: {
                const long long period = 2LL * n;
                long long k = i % period;
                if (k < 0) k += period;
                return static_cast<int>(k < n ? k : period - 1 - k);
            }
            case TextureWrap::Repeat:
            default: {
                long long k = i % n;
                return static_cast<int>(k < 0 ? k + n : k);
            }
        }
    }

    // One axis: the two texel indices (wrapped) and the weight of the second; with nearest,
    // the same texel twice.
    static void axis(float t, int n, TextureWrap mode, bool nearest, int& i0, int& i1, float& f) {
        if (!std::isfinite(t)) t = 0.0f;
        if (mode == TextureWrap::Repeat) {
            t -= std::floor(t);                       // [0, 1] for finite t (1 by round-off near 0-)
            if (!(t >= 0.0f && t <= 1.0f)) t = 0.0f;
        } else if (!(std::abs(t) < 1e6f)) {           // far outside: the edge texel (mirror parity
            t = t < 0.0f ? 0.0f : 1.0f;               // means nothing at float precision there)
        }
        const float x = t * static_cast<float>(n) - 0.5f;  // texel centres at (i + 0.5) / n
        const float x0 = std::floor(x);
        f = x - x0;
        const long long k = static_cast<long long>(x0);
        if (nearest) {
            i0 = i1 = wrap(f < 0.5f ? k : k + 1, n, mode);
            f = 0.0f;
            return;
        }
        i0 = wrap(k, n, mode);
        i1 = wrap(k + 1, n, mode);
    }

    glm::vec3 sample(float u, float v) const {
        int x0, x1, y0, y1;
        float fx, fy;
        axis(u, width, wrap_s, nearest, x0, x1, fx);
        axis(v, height, wrap_t, nearest, y0, y1, fy);
        auto texel = [&](int x, int y) {
            const std::uint8_t* t = texels + (static_cast<std::size_t>(y) * width + x) * 4;
            return glm::vec3(t[0], t[1], t[2]);
        };
        const glm::vec3 top = texel(x0, y0) + fx * (texel(x1, y0) - texel(x0, y0));
        const glm::vec3 bottom = texel(x0, y1) + fx * (texel(x1, y1) - texel(x0, y1));
        return (top + fy * (bottom - top)) * (1.0f / 255.0f);
    }
};

// Light parameters resolved once per draw call.
struct Lighting {
    glm::vec3 key_dir, fill_dir, key_color, fill_color, ambient;
    float specular, shininess;

    explicit Lighting(const RenderSettings& s)
        : key_dir(glm::normalize(s.key_direction)),
          fill_dir(glm::normalize(s.fill_direction)),
          key_color(s.key_color),
          fill_color(s.fill_color),
          ambient(s.ambient),
          specular(s.specular),
          shininess(s.shininess) {}

    // Colour (0..255 scale) of a surface with unit normal n at eye position p.
    glm::vec3 shade(const glm::vec3& n, const glm::vec3& p, const glm::vec3& albedo) const {
        glm::vec3 light = ambient + key_color * std::max(0.0f, glm::dot(n, key_dir)) +
                          fill_color * std::max(0.0f, glm::dot(n, fill_dir));
        glm::vec3 c = albedo * light;
        if (specular > 0.0f) {
            const float len = glm::length(p);
            const glm::vec3 v = len > 0.0f ? -p / len : glm::vec3(0.0f, 0.0f, 1.0f);
            const glm::vec3 h = glm::normalize(key_dir + v);
            const float nh = glm::dot(n, h);
            // Schlick's rational stand-in for pow(nh, shininess): same look, no libm call.
            if (nh > 0.0f) c += key_color * (specular * nh / (shininess - shininess * nh + nh));
        }
        return glm::clamp(c, 0.0f, 1.0f) * 255.0f;
    }
};

inline glm::vec3 load3(const float* a, std::size_t i) {
    return glm::vec3(a[3 * i], a[3 * i + 1], a[3 * i + 2]);
}

inline std::uint32_t pack_rgba(float r, float g, float b) {
    const auto R = static_cast<std::uint32_t>(r + 0.5f);
    const auto G = static_cast<std::uint32_t>(g + 0.5f);
    const auto B = static_cast<std::uint32_t>(b + 0.5f);
    return R | (G << 8) | (B << 16) | 0xFF000000u;
}

// Rounds to the fixed-point grid. floor(x + 0.5) via an offset truncation: deterministic, so
// a vertex shared by two triangles snaps to the same point (the guard band keeps x > -2^20).
inline std::int32_t snap(float v) {
    constexpr double kOffset = 1048576.0;
    return static_cast<std::int32_t>(static_cast<double>(v) * kSubpixel + 0.5 + kOffset) -
           static_cast<std::int32_t>(kOffset);
}

inline float clamp255(float v) { return std::min(255.0f, std::max(0.0f, v)); }

// Parameters shared by every triangle of one draw call.
struct RasterParams {
    bool draw_front;  // draw triangles that show their front (CCW in NDC)
    bool draw_back;
    float wire_width;
    glm::vec3 wire_color;  // 0..255 scale
};

inline FixedVertex to_fixed(const glm::vec4& clip, int W, int H) {
    const float inv_w = 1.0f / clip.w;
    return FixedVertex{snap((clip.x * inv_w * 0.5f + 0.5f) * static_cast<float>(W)),
                       snap((0.5f - clip.y * inv_w * 0.5f) * static_cast<float>(H)),
                       clip.z * inv_w};
}

// Twice the signed area on the y-down grid. Negative means counter-clockwise in NDC (y up),
// OpenGL's front face.
inline std::int64_t signed_area2(const FixedVertex& a, const FixedVertex& b, const FixedVertex& c) {
    return std::int64_t(b.x - a.x) * (c.y - a.y) - std::int64_t(b.y - a.y) * (c.x - a.x);
}

// The first and last pixel whose sample (its centre, at 16 p + 8 on the fixed-point grid) is
// at or after / at or before a fixed-point coordinate: a triangle covers no sample outside
// [first_sample(min), last_sample(max)] of its vertices, and a tiny one often none at all.
inline int first_sample(std::int32_t lo) { return (lo - kSubpixel / 2 + kSubpixel - 1) >> kSubpixelBits; }
inline int last_sample(std::int32_t hi) { return (hi - kSubpixel / 2) >> kSubpixelBits; }

// The samples j in [0, last] of a row where all three edge functions e_k + j step_k are >= 0,
// as [lo, hi] (empty when lo > hi). They are contiguous (an intersection of half-lines): a
// narrow row (most of a dense mesh) steps to them, a wide one solves each half-line exactly
// in integers, so a long thin triangle costs its covered pixels and not its bounding box.
inline void covered_span(std::int64_t e0, std::int64_t e1, std::int64_t e2, const std::int64_t* step,
                         std::int64_t last, std::int64_t& lo, std::int64_t& hi) {
    lo = 0;
    hi = last;
    if (last < kScanWidth) {
        auto inside = [&](std::int64_t j) { return ((e0 + j * step[0]) | (e1 + j * step[1]) | (e2 + j * step[2])) >= 0; };
        while (lo <= last && !inside(lo)) ++lo;
        hi = lo;
        while (hi <= last && inside(hi)) ++hi;
        --hi;
        return;
    }
    const std::int64_t es[3] = {e0, e1, e2};
    for (int k = 0; k < 3; ++k) {
        const std::int64_t e = es[k], s = step[k];
        if (s > 0) {
            if (e < 0) lo = std::max(lo, (s - 1 - e) / s);  // the first j with e + j s >= 0
        } else if (s < 0) {
            hi = e < 0 ? -1 : std::min(hi, e / -s);  // the last one
        } else if (e < 0) {
            hi = -1;
        }
    }
}

// The pixels [x0, x1] x [y0, y1] (inclusive) a fill may write: the whole picture, or one
// tile of it. The edge functions are evaluated exactly (integers) at each pixel whatever the
// rectangle, so a triangle cut by tiles writes the same bits as drawn whole.
struct PixelRect {
    int x0, y0, x1, y1;
};

// The farthest depth stored in a rectangle of the depth buffer (NaN-free: the buffer holds
// depths that passed a `<` test, or the clear value).
inline float max_depth(const Framebuffer& fb, const PixelRect& rect) {
    float far = -std::numeric_limits<float>::infinity();
    for (int y = rect.y0; y <= rect.y1; ++y) {
        const float* row = fb.depth() + static_cast<std::size_t>(y) * fb.width();
        for (int x = rect.x0; x <= rect.x1; ++x) far = std::max(far, row[x]);
    }
    return far;
}

// Fills a triangle with positive winding (area2 > 0) using the top-left rule and the depth
// test. Colours are per vertex, 0..255. edge_mask bit k: draw the wire on the edge opposite
// vertex k. kTex: q[k] = (u/w, v/w, 1/w) of vertex k; these are affine in screen space, so
// each pixel's (u, v) = (q.x, q.y) / q.z is perspective-correct, and its colour is multiplied
// by tex->sample(u, v).
// Returns the number of samples that passed the depth test (and were written).
template <bool kWire, bool kTex>
std::size_t fill_triangle(Framebuffer& fb, const PixelRect& rect, const FixedVertex& v0, const FixedVertex& v1,
                   const FixedVertex& v2, std::int64_t area2, const glm::vec3& c0,
                   const glm::vec3& c1, const glm::vec3& c2, unsigned edge_mask,
                   const RasterParams& params, const Sampler* tex, const glm::vec3* q) {
    const int W = fb.width();
    const int min_px = std::max(rect.x0, first_sample(std::min({v0.x, v1.x, v2.x})));
    const int max_px = std::min(rect.x1, last_sample(std::max({v0.x, v1.x, v2.x})));
    const int min_py = std::max(rect.y0, first_sample(std::min({v0.y, v1.y, v2.y})));
    const int max_py = std::min(rect.y1, last_sample(std::max({v0.y, v1.y, v2.y})));
    if (min_px > max_px || min_py > max_py) return 0;

    // Edge k runs between the two vertices other than k: E_12 weighs v0, E_20 v1, E_01 v2.
    // E_ab(p) = (bx - ax)(py - ay) - (by - ay)(px - ax); one pixel right adds -(by - ay) * 16,
    // one pixel down adds (bx - ax) * 16.
    const std::int32_t dx[3] = {v2.x - v1.x, v0.x - v2.x, v1.x - v0.x};
    const std::int32_t dy[3] = {v2.y - v1.y, v0.y - v2.y, v1.y - v0.y};
    const FixedVertex* start[3] = {&v1, &v2, &v0};
    const std::int32_t sx = (min_px << kSubpixelBits) + kSubpixel / 2;
    const std::int32_t sy = (min_py << kSubpixelBits) + kSubpixel / 2;
    std::int64_t step_x[3], step_y[3], row[3];
    for (int k = 0; k < 3; ++k) {
        step_x[k] = -std::int64_t(dy[k]) * kSubpixel;
        step_y[k] = std::int64_t(dx[k]) * kSubpixel;
        // Top-left rule (positive winding, y down): "top" is dy == 0 && dx > 0, "left" is
        // dy < 0. A sample exactly on any other edge belongs to the neighbour (bias -1).
        const bool top_left = dy[k] < 0 || (dy[k] == 0 && dx[k] > 0);
        row[k] = std::int64_t(dx[k]) * (sy - start[k]->y) - std::int64_t(dy[k]) * (sx - start[k]->x) -
                 (top_left ? 0 : 1);
    }

    const float inv_area = 1.0f / static_cast<float>(area2);
    const float z0 = v0.z, dz1 = v1.z - v0.z, dz2 = v2.z - v0.z;
    const glm::vec3 dc1 = c1 - c0, dc2 = c2 - c0;
    glm::vec3 q0(0.0f), dq1(0.0f), dq2(0.0f);
    if (kTex) {
        q0 = q[0];
        dq1 = q[1] - q[0];
        dq2 = q[2] - q[0];
    }

    // Wireframe: distance in pixels from the sample to each drawn edge. An edge that is not
    // drawn (inside a clipped polygon) gets scale 0 and a far offset.
    float ws[3] = {0.0f, 0.0f, 0.0f}, wo[3] = {0.0f, 0.0f, 0.0f};
    if (kWire) {
        for (int k = 0; k < 3; ++k) {
            const float len = std::sqrt(float(dx[k]) * float(dx[k]) + float(dy[k]) * float(dy[k]));
            if ((edge_mask & (1u << k)) && len > 0.0f) {
                ws[k] = 1.0f / (len * kSubpixel);
            } else {
                wo[k] = 1e6f;
            }
        }
    }

    std::uint32_t* color = fb.color();
    float* depth = fb.depth();
    std::size_t written = 0;
    for (int py = min_py; py <= max_py; ++py) {
        std::int64_t e0 = row[0], e1 = row[1], e2 = row[2];
        row[0] += step_y[0];
        row[1] += step_y[1];
        row[2] += step_y[2];
        std::uint32_t* crow = color + static_cast<std::size_t>(py) * W;
        float* zrow = depth + static_cast<std::size_t>(py) * W;
        std::int64_t lo, hi;
        covered_span(e0, e1, e2, step_x, max_px - min_px, lo, hi);
        if (lo > hi) continue;
        e0 += lo * step_x[0];
        e1 += lo * step_x[1];
        e2 += lo * step_x[2];
        const int last = min_px + static_cast<int>(hi);
        for (int px = min_px + static_cast<int>(lo); px <= last; ++px) {
            const float l1 = static_cast<float>(e1) * inv_area;
            const float l2 = static_cast<float>(e2) * inv_area;
            const float z = z0 + l1 * dz1 + l2 * dz2;
            if (z < zrow[px]) {  // early depth rejection: colour only what is visible
                zrow[px] = z;
                float r = c0.r + l1 * dc1.r + l2 * dc2.r;
                float g = c0.g + l1 * dc1.g + l2 * dc2.g;
                float b = c0.b + l1 * dc1.b + l2 * dc2.b;
                if (kTex) {
                    const glm::vec3 uvq = q0 + l1 * dq1 + l2 * dq2;
                    const float inv_q = 1.0f / uvq.z;
                    const glm::vec3 t = tex->sample(uvq.x * inv_q, uvq.y * inv_q);
                    r *= t.r;
                    g *= t.g;
                    b *= t.b;
                }
                if (kWire) {
                    const float d = std::min({float(e0) * ws[0] + wo[0], float(e1) * ws[1] + wo[1],
                                              float(e2) * ws[2] + wo[2]});
                    const float a = std::min(1.0f, std::max(0.0f, params.wire_width + 0.5f - d));
                    r += a * (params.wire_color.r - r);
                    g += a * (params.wire_color.g - g);
                    b += a * (params.wire_color.b - b);
                }
                crow[px] = pack_rgba(clamp255(r), clamp255(g), clamp255(b));
                ++written;
            }
            e0 += step_x[0];
            e1 += step_x[1];
            e2 += step_x[2];
        }
    }
    return written;
}

// Orients a triangle, drops it if its side is not drawn in this pass, asks `shade(front,
// colors[3])` for the colours of the side that shows, and hands it with positive winding to
// emit(v0, v1, v2, area2, c0, c1, c2, edge_mask, q). kTex: q holds the three vertices'
// (u/w, v/w, 1/w).
template <bool kTex, class ShadeFn, class EmitFn>
void orient_triangle(const FixedVertex& v0, const FixedVertex& v1, const FixedVertex& v2,
                     unsigned edge_mask, const RasterParams& params, ShadeFn&& shade,
                     const glm::vec3* q, EmitFn&& emit) {
    const std::int64_t area2 = signed_area2(v0, v1, v2);
    if (area2 == 0) return;
    const bool front = area2 < 0;
    if (front ? !params.draw_front : !params.draw_back) return;
    glm::vec3 c[3];
    shade(front, c);
    if (front) {  // make the winding positive: v1 and v2 trade places, and so do edges 1 and 2
        const unsigned mask = (edge_mask & 1u) | ((edge_mask & 2u) << 1) | ((edge_mask & 4u) >> 1);
        const glm::vec3 qs[3] = {kTex ? q[0] : glm::vec3(0.0f), kTex ? q[2] : glm::vec3(0.0f),
                                 kTex ? q[1] : glm::vec3(0.0f)};
        emit(v0, v2, v1, -area2, c[0], c[2], c[1], mask, qs);
    } else {
        emit(v0, v1, v2, area2, c[0], c[1], c[2], edge_mask, q);
    }
}

// Signed distance of a clip-space point to clip plane i (>= 0 inside).
inline float plane_distance(const glm::vec4& c, int plane, float gx, float gy) {
    switch (plane) {
        case 0: return c.z + c.w;
        case 1: return gx * c.w - c.x;
        case 2: return gx * c.w + c.x;
        case 3: return gy * c.w - c.y;
        default: return gy * c.w + c.y;
    }
}

inline std::uint8_t outcode(const glm::vec4& c, float gx, float gy) {
    std::uint8_t code = 0;
    if (c.z < -c.w) code |= kNear;
    if (c.x > gx * c.w) code |= kRight;
    if (c.x < -gx * c.w) code |= kLeft;
    if (c.y > gy * c.w) code |= kTop;
    if (c.y < -gy * c.w) code |= kBottom;
    return code;
}

// Clips a triangle that crosses the near plane or the guard band and hands the pieces that
// show a drawn side to emit (as orient_triangle does).
template <bool kTex, class EmitFn>
void clip_triangle(int W, int H, const std::array<ClipVertex, 3>& tri, std::uint8_t code_or,
                   float gx, float gy, const RasterParams& params, EmitFn&& emit) {
    // Sutherland-Hodgman in homogeneous space. edge[i] says whether the polygon edge from
    // vertex i to vertex i+1 is part of an original triangle edge (for the wireframe).
    constexpr int kMax = 3 + kNumClipPlanes;
    ClipVertex poly[kMax], next[kMax];
    bool edge[kMax], next_edge[kMax];
    int n = 3;
    for (int i = 0; i < 3; ++i) {
        poly[i] = tri[i];
        edge[i] = true;
    }
    for (int plane = 0; plane < kNumClipPlanes && n >= 3; ++plane) {
        if (!(code_or & (1u << plane))) continue;
        int m = 0;
        for (int i = 0; i < n; ++i) {
            const ClipVertex& a = poly[i];
            const ClipVertex& b = poly[(i + 1) % n];
            const float da = plane_distance(a.clip, plane, gx, gy);
            const float db = plane_distance(b.clip, plane, gx, gy);
            const bool a_in = da >= 0.0f, b_in = db >= 0.0f;
            if (a_in) {
                next[m] = a;
                next_edge[m++] = edge[i];  // a -> b, or a -> the exit point
            }
            if (a_in != b_in) {
                const float t = da / (da - db);
                next[m] = ClipVertex{a.clip + t * (b.clip - a.clip), a.front + t * (b.front - a.front),
                                     a.back + t * (b.back - a.back), a.uv + t * (b.uv - a.uv)};
                next_edge[m++] = a_in ? false : edge[i];  // along the plane, or entry -> b
            }
        }
        n = m;
        std::copy(next, next + m, poly);
        std::copy(next_edge, next_edge + m, edge);
    }
    if (n < 3) return;
    FixedVertex s[kMax];
    glm::vec3 q[kMax];
    for (int i = 0; i < n; ++i) {
        s[i] = to_fixed(poly[i].clip, W, H);
        const float inv_w = 1.0f / poly[i].clip.w;
        q[i] = glm::vec3(poly[i].uv * inv_w, inv_w);
    }
    for (int i = 1; i + 1 < n; ++i) {
        unsigned mask = 0;
        if (edge[i]) mask |= 1u;                        // v_i -> v_{i+1}: opposite v0
        if (i + 1 == n - 1 && edge[n - 1]) mask |= 2u;  // v_{i+1} -> v0: opposite v_i
        if (i == 1 && edge[0]) mask |= 4u;              // v0 -> v_1: opposite v_{i+1}
        const ClipVertex *p0 = &poly[0], *p1 = &poly[i], *p2 = &poly[i + 1];
        const glm::vec3 qi[3] = {q[0], q[i], q[i + 1]};
        orient_triangle<kTex>(s[0], s[i], s[i + 1], mask, params,
                              [&](bool front, glm::vec3* c) {
                                  c[0] = front ? p0->front : p0->back;
                                  c[1] = front ? p1->front : p1->back;
                                  c[2] = front ? p2->front : p2->back;
                              },
                              qi, emit);
    }
}

// Unit sphere (radius 1) as a UV grid: positions, normals and faces.
struct UnitMesh {
    std::vector<float> positions;
    std::vector<float> normals;
    std::vector<std::int32_t> faces;
};

const UnitMesh& unit_sphere() {
    static const UnitMesh mesh = [] {
        constexpr int kSlices = 18, kStacks = 12;
        constexpr float kPi = 3.14159265358979f;
        UnitMesh m;
        for (int i = 0; i <= kStacks; ++i) {
            const float theta = kPi * static_cast<float>(i) / kStacks;
            for (int j = 0; j <= kSlices; ++j) {
                const float phi = 2.0f * kPi * static_cast<float>(j) / kSlices;
                const float x = std::sin(theta) * std::cos(phi), y = std::cos(theta),
                            z = std::sin(theta) * std::sin(phi);
                m.positions.insert(m.positions.end(), {x, y, z});
                m.normals.insert(m.normals.end(), {x, y, z});
            }
        }
        for (int i = 0; i < kStacks; ++i) {
            for (int j = 0; j < kSlices; ++j) {
                const int a = i * (kSlices + 1) + j, b = a + kSlices + 1;
                // Counter-clockwise seen from outside.
                if (i > 0) m.faces.insert(m.faces.end(), {a, a + 1, b});
                if (i + 1 < kStacks) m.faces.insert(m.faces.end(), {a + 1, b + 1, b});
            }
        }
        return m;
    }();
    return mesh;
}

// The cube [-0.5, 0.5]^3 with one normal per face (24 vertices, 12 triangles).
const UnitMesh& unit_cube() {
    static const UnitMesh mesh = [] {
        UnitMesh m;
        for (int axis = 0; axis < 3; ++axis) {
            for (int sign = -1; sign <= 1; sign += 2) {
                const int u = (axis + 1) % 3, v = (axis + 2) % 3;
                const auto base = static_cast<std::int32_t>(m.positions.size() / 3);
                const float corners[4][2] = {{-0.5f, -0.5f}, {0.5f, -0.5f}, {0.5f, 0.5f}, {-0.5f, 0.5f}};
                for (const auto& c : corners) {
                    float p[3], nrm[3] = {0.0f, 0.0f, 0.0f};
                    p[axis] = 0.5f * sign;
                    p[u] = c[0];
                    p[v] = sign > 0 ? c[1] : -c[1];  // keep the winding outward on both sides
                    nrm[axis] = static_cast<float>(sign);
                    m.positions.insert(m.positions.end(), {p[0], p[1], p[2]});
                    m.normals.insert(m.normals.end(), {nrm[0], nrm[1], nrm[2]});
                }
                m.faces.insert(m.faces.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
            }
        }
        return m;
    }();
    return mesh;
}

}  // namespace

// ---------------------------------------------------------------------------------------
// Framebuffer

Framebuffer::Framebuffer(int width, int height) { resize(width, height); }

void Framebuffer::resize(int width, int height) {
    if (width < 0 || height < 0) {
        throw std::invalid_argument("Framebuffer size must be >= 0, got " + std::to_string(width) +
                                    "x" + std::to_string(height));
    }
    width_ = width;
    height_ = height;
    color_.resize(num_pixels());
    depth_.resize(num_pixels());
}

void Framebuffer::clear(const glm::vec3& top, const glm::vec3& bottom) {
    for (int y = 0; y < height_; ++y) {
        const float t = height_ > 1 ? static_cast<float>(y) / static_cast<float>(height_ - 1) : 0.0f;
        const glm::vec3 c = glm::clamp(top + t * (bottom - top), 0.0f, 1.0f) * 255.0f;
        const std::uint32_t packed = pack_rgba(c.r, c.g, c.b);
        std::fill_n(color_.begin() + static_cast<std::ptrdiff_t>(y) * width_, width_, packed);
    }
    clear_depth();
}

void Framebuffer::clear_depth() { std::fill(depth_.begin(), depth_.end(), 1.0f); }

void Framebuffer::read_rgba8(std::uint8_t* out) const {
    std::copy_n(reinterpret_cast<const std::uint8_t*>(color_.data()), num_pixels() * 4, out);
}

void Framebuffer::read_rgba_f32(float* out) const {
    // A plain multiply vectorises (a lookup table would gather byte by byte).
    const auto* bytes = reinterpret_cast<const std::uint8_t*>(color_.data());
    const std::size_t n = num_pixels() * 4;
    constexpr float kScale = 1.0f / 255.0f;
    std::size_t i = 0;
#if defined(__SSE2__)
    // Megabytes that are not read back soon: streaming stores skip fetching the destination
    // lines first, which is a third of the memory traffic of this copy.
    for (; i < n && (reinterpret_cast<std::uintptr_t>(out + i) & 15) != 0; ++i)
        out[i] = static_cast<float>(bytes[i]) * kScale;
    const __m128 scale = _mm_set1_ps(kScale);
    const __m128i zero = _mm_setzero_si128();
    for (; i + 16 <= n; i += 16) {
        const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(bytes + i));
        const __m128i lo = _mm_unpacklo_epi8(b, zero), hi = _mm_unpackhi_epi8(b, zero);
        _mm_stream_ps(out + i, _mm_mul_ps(_mm_cvtepi32_ps(_mm_unpacklo_epi16(lo, zero)), scale));
        _mm_stream_ps(out + i + 4, _mm_mul_ps(_mm_cvtepi32_ps(_mm_unpackhi_epi16(lo, zero)), scale));
        _mm_stream_ps(out + i + 8, _mm_mul_ps(_mm_cvtepi32_ps(_mm_unpacklo_epi16(hi, zero)), scale));
        _mm_stream_ps(out + i + 12, _mm_mul_ps(_mm_cvtepi32_ps(_mm_unpackhi_epi16(hi, zero)), scale));
    }
    _mm_sfence();
#endif
    for (; i < n; ++i) out[i] = static_cast<float>(bytes[i]) * kScale;
}

// ---------------------------------------------------------------------------------------
// Rasterizer

void Rasterizer::draw_mesh(Framebuffer& fb, const MeshArrays& mesh, const glm::mat4& view,
                           const glm::mat4& proj, const RenderSettings& settings) {
    const std::int32_t* f = mesh.faces;
    const auto V = static_cast<std::int64_t>(mesh.num_vertices);
    for (std::size_t i = 0; i < mesh.num_faces * 3; ++i) {
        if (f[i] < 0 || f[i] >= V) {
            throw std::invalid_argument("face " + std::to_string(i / 3) + " has vertex index " +
                                        std::to_string(f[i]) + ", outside [0, " +
                                        std::to_string(V) + ")");
        }
    }
    if (mesh.texture.texels != nullptr) {
        if (mesh.texcoords == nullptr) {
            throw std::invalid_argument("a texture needs texcoords (V, 2); the mesh has none");
        }
        if (mesh.texture.width < 1 || mesh.texture.height < 1) {
            throw std::invalid_argument("texture size must be >= 1x1, got " +
                                        std::to_string(mesh.texture.width) + "x" +
                                        std::to_string(mesh.texture.height));
        }
    }
    draw_triangles(fb, mesh.positions, mesh.normals, mesh.colors, mesh.faces, mesh.num_vertices,
                   mesh.num_faces, glm::mat4(1.0f), view, proj, settings, mesh.texcoords,
                   mesh.texture, glm::vec3(mesh.base_color_factor));
}

void Rasterizer::draw_triangles(Framebuffer& fb, const float* positions, const float* normals,
                                const float* colors, const std::int32_t* faces,
                                std::size_t num_vertices, std::size_t num_faces,
                                const glm::mat4& model, const glm::mat4& view,
                                const glm::mat4& proj, const RenderSettings& settings,
                                const float* texcoords, const TextureRGBA8& texture,
                                const glm::vec3& factor) {
    const int W = fb.width(), H = fb.height();
    if (W == 0 || H == 0 || num_faces == 0) return;
    const bool textured = texture.texels != nullptr && texcoords != nullptr;
    const Sampler sampler{texture.texels, texture.width, texture.height, texture.wrap_s, texture.wrap_t,
                          texture.nearest};
    // The albedo before lighting; a factor of 1 multiplies exactly, so untextured draws keep
    // their bits.
    const glm::vec3 plain = textured ? glm::vec3(1.0f) : settings.base_color;
    auto albedo_of = [&](std::size_t i) { return (colors ? load3(colors, i) : plain) * factor; };
    auto load_uv = [&](std::size_t i) { return glm::vec2(texcoords[2 * i], texcoords[2 * i + 1]); };

    const Lighting lighting(settings);
    const bool smooth = settings.shading == Shading::Smooth && normals != nullptr;
    const bool cull = settings.cull_back_faces;
    const glm::mat4 model_view = view * model;
    const glm::mat3 normal_matrix = glm::transpose(glm::inverse(glm::mat3(model_view)));
    const float gx = kGuardBandPixels / static_cast<float>(W);
    const float gy = kGuardBandPixels / static_cast<float>(H);

    // How the work is cut. Every pixel sees the triangles that cover it in the same order
    // (front faces in face order, then the deferred back faces in face order) however many
    // threads run and however the picture is cut into tiles, and the depth test keeps the
    // first of equal depths: the picture is the same bits on 1 and N threads.
    const int threads = num_faces >= min_parallel_faces()
                            ? (threads_ > 0 ? threads_ : std::min(resolve_threads(0), 1 + idle_cores()))
                            : 1;
    const bool tiled = threads > 1;
    const int tile_w = tiled ? kTileSize : W, tile_h = tiled ? kTileSize : H;
    const int tiles_x = (W + tile_w - 1) / tile_w, tiles_y = (H + tile_h - 1) / tile_h;
    const std::size_t num_tiles = static_cast<std::size_t>(tiles_x) * tiles_y;
    const std::size_t chunk_faces = tiled ? kChunkFaces : num_faces;
    const std::size_t num_chunks = (num_faces + chunk_faces - 1) / chunk_faces;
    const std::size_t num_blocks = (num_vertices + kVertexBlock - 1) / kVertexBlock;

    // Vertex stage. The scratch buffers grow only when a bigger mesh comes along.
    if (clip_.size() < num_vertices) {
        clip_.resize(num_vertices);
        eye_.resize(num_vertices);
        fixed_.resize(num_vertices);
        outcode_.resize(num_vertices);
        front_.resize(num_vertices);
        back_.resize(num_vertices);
        unit_normal_.resize(num_vertices);
        needed_.reset(new std::atomic<std::uint8_t>[num_vertices]);
    }
    if (textured && uvq_.size() < num_vertices) uvq_.resize(num_vertices);
    if (!smooth && flat_.size() < num_faces) flat_.resize(num_faces);
    if (chunks_.size() < num_chunks) chunks_.resize(num_chunks);
    run_parallel(num_blocks, threads, [&](std::size_t block, int) {
        const std::size_t end = std::min(num_vertices, (block + 1) * kVertexBlock);
        for (std::size_t i = block * kVertexBlock; i < end; ++i) {
            const glm::vec4 eye = model_view * glm::vec4(load3(positions, i), 1.0f);
            clip_[i] = proj * eye;
            eye_[i] = glm::vec3(eye);
            outcode_[i] = outcode(clip_[i], gx, gy);
            if (outcode_[i] == 0) {
                fixed_[i] = to_fixed(clip_[i], W, H);
                if (textured) {
                    const float inv_w = 1.0f / clip_[i].w;
                    uvq_[i] = glm::vec3(load_uv(i) * inv_w, inv_w);
                }
            }
            if (smooth) {
                // Lit later, and only if a face that is drawn uses the vertex (on a closed mesh
                // about half the vertices are on faces turned away).
                glm::vec3 n = normal_matrix * load3(normals, i);
                const float len = glm::length(n);
                if (len > 0.0f) n /= len;
                unit_normal_[i] = n;
                needed_[i].store(0, std::memory_order_relaxed);
            } else {
                front_[i] = albedo_of(i);  // lit per face below
            }
        }
    });
    // On one thread a vertex is lit the first time a drawn face needs it (no second pass over
    // the vertices); on several the setup only marks it and a parallel pass lights the marked.
    auto need = [&](std::int32_t i) {
        if (tiled) {
            needed_[i].store(1, std::memory_order_relaxed);
        } else if (!needed_[i].load(std::memory_order_relaxed)) {
            const glm::vec3 albedo = albedo_of(static_cast<std::size_t>(i));
            front_[i] = lighting.shade(unit_normal_[i], eye_[i], albedo);
            if (!cull) back_[i] = lighting.shade(-unit_normal_[i], eye_[i], albedo);
            needed_[i].store(1, std::memory_order_relaxed);
        }
    };

    // Front faces first, then the back faces collected on the way: on a closed mesh the back
    // faces are hidden and fail the early depth test in a well-predicted branch.
    const RasterParams front_only{true, false, settings.wire_width,
                                  glm::clamp(settings.wire_color, 0.0f, 1.0f) * 255.0f};
    RasterParams back_only = front_only, both_sides = front_only;
    back_only.draw_front = false;
    back_only.draw_back = true;
    both_sides.draw_back = !cull;
    const bool defer_back = !cull;

    // Setup: each chunk of faces (in parallel) sorts its faces into the tiles their pixel
    // bounds touch, as face indices (front pass or back pass) or, for the few that are clipped,
    // as the clipped pieces themselves. Flat shading lights each face here. On one thread
    // there is one tile, the picture, and the front faces are drawn as they come.
    auto sample_box = [&](const FixedVertex& a, const FixedVertex& b, const FixedVertex& c, PixelRect& box) {
        box.x0 = std::max(0, first_sample(std::min({a.x, b.x, c.x})));
        box.x1 = std::min(W - 1, last_sample(std::max({a.x, b.x, c.x})));
        box.y0 = std::max(0, first_sample(std::min({a.y, b.y, c.y})));
        box.y1 = std::min(H - 1, last_sample(std::max({a.y, b.y, c.y})));
        return box.x0 <= box.x1 && box.y0 <= box.y1;  // else it covers no pixel's sample
    };
    auto bin = [&](std::vector<std::vector<std::uint32_t>>& lists, std::uint32_t entry, const FixedVertex& a,
                   const FixedVertex& b, const FixedVertex& c) {
        PixelRect box;
        if (!sample_box(a, b, c, box)) return;
        for (int ty = box.y0 / tile_h; ty <= box.y1 / tile_h; ++ty)
            for (int tx = box.x0 / tile_w; tx <= box.x1 / tile_w; ++tx)
                lists[static_cast<std::size_t>(ty) * tiles_x + tx].push_back(entry);
    };
    auto face_frame = [&](std::int32_t i0, std::int32_t i1, std::int32_t i2, glm::vec3& normal,
                          glm::vec3& centroid, glm::vec3& albedo) {
        const glm::vec3& p0 = eye_[i0];
        normal = glm::cross(eye_[i1] - p0, eye_[i2] - p0);
        const float len = glm::length(normal);
        if (!(len > 0.0f)) return false;  // degenerate in 3D
        normal /= len;
        centroid = (p0 + eye_[i1] + eye_[i2]) / 3.0f;
        albedo = (front_[i0] + front_[i1] + front_[i2]) / 3.0f;
        return true;
    };
    // One chunk's faces in order: front_face(t) and back_face(t) for the unclipped faces that
    // cover a sample (lit by then), piece(...) for each piece of a clipped one.
    auto setup = [&](std::size_t chunk, auto&& front_face, auto&& back_face, auto&& piece) {
        const std::size_t end = std::min(num_faces, (chunk + 1) * chunk_faces);
        for (std::size_t t = chunk * chunk_faces; t < end; ++t) {
            const std::int32_t i0 = faces[3 * t], i1 = faces[3 * t + 1], i2 = faces[3 * t + 2];
            const std::uint8_t c0 = outcode_[i0], c1 = outcode_[i1], c2 = outcode_[i2];
            if (c0 & c1 & c2) continue;  // entirely outside one plane
            const bool clipped = (c0 | c1 | c2) != 0;
            glm::vec3 normal(0.0f), centroid(0.0f), albedo(0.0f);
            if (!smooth && !face_frame(i0, i1, i2, normal, centroid, albedo)) continue;
            if (!clipped) {
                const std::int64_t area2 = signed_area2(fixed_[i0], fixed_[i1], fixed_[i2]);
                if (area2 == 0) continue;
                const bool front = area2 < 0;
                if (!front && !defer_back) continue;  // culled
                PixelRect box;
                if (!sample_box(fixed_[i0], fixed_[i1], fixed_[i2], box)) continue;
                if (smooth) {
                    need(i0);
                    need(i1);
                    need(i2);
                } else {
                    flat_[t] = lighting.shade(front ? normal : -normal, centroid, albedo);
                }
                if (front) {
                    front_face(static_cast<std::uint32_t>(t));
                } else {
                    back_face(static_cast<std::uint32_t>(t));
                }
                continue;
            }
            // Rare: clip once, with the colours of both sides.
            glm::vec3 f[3], bk[3];
            const std::int32_t idx[3] = {i0, i1, i2};
            for (int k = 0; k < 3; ++k) {
                if (smooth) {
                    const std::int32_t i = idx[k];
                    const glm::vec3 a = albedo_of(static_cast<std::size_t>(i));
                    f[k] = lighting.shade(unit_normal_[i], eye_[i], a);
                    bk[k] = cull ? glm::vec3(0.0f) : lighting.shade(-unit_normal_[i], eye_[i], a);
                } else {
                    f[k] = lighting.shade(normal, centroid, albedo);
                    bk[k] = lighting.shade(-normal, centroid, albedo);
                }
            }
            auto uv = [&](std::int32_t i) { return textured ? load_uv(static_cast<std::size_t>(i)) : glm::vec2(0.0f); };
            const std::array<ClipVertex, 3> tri{ClipVertex{clip_[i0], f[0], bk[0], uv(i0)},
                                                ClipVertex{clip_[i1], f[1], bk[1], uv(i1)},
                                                ClipVertex{clip_[i2], f[2], bk[2], uv(i2)}};
            clip_triangle<true>(W, H, tri, c0 | c1 | c2, gx, gy, both_sides, piece);
        }
    };
    auto clear_chunk = [&](BinChunk& ch) {
        if (ch.front.size() < num_tiles) {
            ch.front.resize(num_tiles);
            ch.back.resize(num_tiles);
        }
        for (std::size_t k = 0; k < num_tiles; ++k) {
            ch.front[k].clear();
            ch.back[k].clear();
        }
        ch.pieces.clear();
    };

    auto run = [&](auto wire_tag, auto tex_tag) {
        constexpr bool kWire = decltype(wire_tag)::value;
        constexpr bool kTex = decltype(tex_tag)::value;
        // Drawing into one rectangle: body(fill, draw_face). With `coarse`, a coarse depth test:
        // the farthest depth in the rectangle, recomputed after every rectangle-full of writes
        // (depths only decrease, so a stale value is merely less strict); a triangle whose
        // nearest vertex is farther than it, by more than the rounding of the interpolation,
        // fails the depth test at every sample and is skipped whole.
        auto paint = [&](const PixelRect& rect, bool coarse, auto&& body) {
            float far = coarse ? max_depth(fb, rect) : std::numeric_limits<float>::infinity();
            std::size_t since = 0;
            const std::size_t area = static_cast<std::size_t>(rect.x1 - rect.x0 + 1) * (rect.y1 - rect.y0 + 1);
            auto fill = [&](const FixedVertex& a, const FixedVertex& b, const FixedVertex& c, std::int64_t area2,
                            const glm::vec3& ca, const glm::vec3& cb, const glm::vec3& cc, unsigned mask,
                            const glm::vec3* q) {
                if (coarse) {
                    const float near_z = std::min({a.z, b.z, c.z});
                    const float spread = std::max({a.z, b.z, c.z}) - near_z;
                    if (near_z - kDepthSlack * (1.0f + std::abs(near_z) + spread) >= far) return;
                }
                since += fill_triangle<kWire, kTex>(fb, rect, a, b, c, area2, ca, cb, cc, mask, front_only, &sampler, q);
                if (coarse && since >= area) {
                    far = max_depth(fb, rect);
                    since = 0;
                }
            };
            auto draw_face = [&](std::uint32_t t, const RasterParams& params) {
                const std::int32_t i0 = faces[3 * t], i1 = faces[3 * t + 1], i2 = faces[3 * t + 2];
                const glm::vec3 q[3] = {kTex ? uvq_[i0] : glm::vec3(0.0f), kTex ? uvq_[i1] : glm::vec3(0.0f),
                                        kTex ? uvq_[i2] : glm::vec3(0.0f)};
                orient_triangle<kTex>(fixed_[i0], fixed_[i1], fixed_[i2], kAllEdges, params,
                                      [&](bool front, glm::vec3* c) {
                                          if (smooth) {
                                              const std::vector<glm::vec3>& side = front ? front_ : back_;
                                              c[0] = side[i0];
                                              c[1] = side[i1];
                                              c[2] = side[i2];
                                          } else {
                                              c[0] = c[1] = c[2] = flat_[t];
                                          }
                                      },
                                      q, fill);
            };
            body(fill, draw_face);
        };

        if (!tiled) {  // one thread: one pass, the back faces after
            BinChunk& ch = chunks_[0];
            clear_chunk(ch);
            paint(PixelRect{0, 0, W - 1, H - 1}, false, [&](auto& fill, auto& draw_face) {
                setup(0, [&](std::uint32_t t) { draw_face(t, front_only); },
                      [&](std::uint32_t t) { ch.back[0].push_back(t); }, fill);
                for (const std::uint32_t t : ch.back[0]) draw_face(t, back_only);
            });
            return;
        }

        run_parallel(num_chunks, threads, [&](std::size_t chunk, int) {
            BinChunk& ch = chunks_[chunk];
            clear_chunk(ch);
            setup(chunk, [&](std::uint32_t t) { bin(ch.front, t, fixed_[faces[3 * t]], fixed_[faces[3 * t + 1]], fixed_[faces[3 * t + 2]]); },
                  [&](std::uint32_t t) { bin(ch.back, t, fixed_[faces[3 * t]], fixed_[faces[3 * t + 1]], fixed_[faces[3 * t + 2]]); },
                  [&](const FixedVertex& a, const FixedVertex& b, const FixedVertex& c, std::int64_t area2,
                      const glm::vec3& ca, const glm::vec3& cb, const glm::vec3& cc, unsigned mask, const glm::vec3* q) {
                      const auto piece = static_cast<std::uint32_t>(ch.pieces.size());
                      ch.pieces.push_back(Piece{{a, b, c}, area2, {ca, cb, cc}, {q[0], q[1], q[2]}, mask});
                      bin(ch.front, piece | kPieceBit, a, b, c);
                  });
        });

        // Smooth shading: light the vertices of the faces that are drawn, both sides unless culled.
        if (smooth) {
            run_parallel(num_blocks, threads, [&](std::size_t block, int) {
                const std::size_t end = std::min(num_vertices, (block + 1) * kVertexBlock);
                for (std::size_t i = block * kVertexBlock; i < end; ++i) {
                    if (!needed_[i].load(std::memory_order_relaxed)) continue;
                    const glm::vec3 albedo = albedo_of(i);
                    front_[i] = lighting.shade(unit_normal_[i], eye_[i], albedo);
                    if (!cull) back_[i] = lighting.shade(-unit_normal_[i], eye_[i], albedo);
                }
            });
        }

        // Tiles, in parallel: each draws its lists in order, chunk by chunk, front pass then back.
        run_parallel(num_tiles, threads, [&](std::size_t k, int) {
            const int tx = static_cast<int>(k % tiles_x), ty = static_cast<int>(k / tiles_x);
            const PixelRect rect{tx * tile_w, ty * tile_h, std::min(W, (tx + 1) * tile_w) - 1,
                                 std::min(H, (ty + 1) * tile_h) - 1};
            paint(rect, true, [&](auto& fill, auto& draw_face) {
                for (std::size_t chunk = 0; chunk < num_chunks; ++chunk) {
                    const BinChunk& ch = chunks_[chunk];
                    for (const std::uint32_t e : ch.front[k]) {
                        if (e & kPieceBit) {
                            const Piece& p = ch.pieces[e & ~kPieceBit];
                            fill(p.v[0], p.v[1], p.v[2], p.area2, p.c[0], p.c[1], p.c[2], p.mask, p.q);
                        } else {
                            draw_face(e, front_only);
                        }
                    }
                }
                for (std::size_t chunk = 0; chunk < num_chunks; ++chunk)
                    for (const std::uint32_t e : chunks_[chunk].back[k]) draw_face(e, back_only);
            });
        });
    };
    auto run_tex = [&](auto wire_tag) {
        if (textured) {
            run(wire_tag, std::true_type{});
        } else {
            run(wire_tag, std::false_type{});
        }
    };
    if (settings.wireframe) {
        run_tex(std::true_type{});
    } else {
        run_tex(std::false_type{});
    }
}

void Rasterizer::draw_skeleton(Framebuffer& fb, const glm::mat4* joint_to_world,
                               const std::int32_t* parents, std::size_t num_joints,
                               const glm::mat4& view, const glm::mat4& proj,
                               const SkeletonStyle& style, const RenderSettings& settings) {
    for (std::size_t j = 0; j < num_joints; ++j) {
        if (parents[j] < -1 || parents[j] >= static_cast<std::int64_t>(num_joints)) {
            throw std::invalid_argument("joint " + std::to_string(j) + " has parent " +
                                        std::to_string(parents[j]) + ", outside [-1, " +
                                        std::to_string(num_joints) + ")");
        }
    }
    for (const auto* sizes : {&style.joint_radii, &style.bone_widths}) {
        if (!sizes->empty() && sizes->size() != num_joints) {
            throw std::invalid_argument(std::string(sizes == &style.joint_radii ? "joint_radii" : "bone_widths") +
                                        " has " + std::to_string(sizes->size()) + " entries for " +
                                        std::to_string(num_joints) + " joints (need J, or none)");
        }
    }
    if (style.on_top) fb.clear_depth();

    RenderSettings s = settings;
    s.shading = Shading::Smooth;
    s.wireframe = false;
    s.cull_back_faces = true;  // spheres and boxes are closed and wound outward

    // Bones: the unit cube, translated by 0.5 along z, scaled to (w, w, L), rotated so that z
    // points from the parent to the child, placed in the parent's frame.
    const UnitMesh& cube = unit_cube();
    s.base_color = style.bone_color;
    // A parent frame with scale or shear (glTF joints) would stretch the box's width: the box
    // is then placed in the frame's rigid part (its 3x3 orthonormalised by Gram-Schmidt,
    // x first); a rigid frame is used as it is.
    auto rigid_frame = [](const glm::mat4& m) {
        const glm::mat3 a(m);
        const glm::mat3 e = glm::transpose(a) * a;
        bool rigid = true;
        for (int c = 0; c < 3; ++c)
            for (int r = 0; r < 3; ++r) rigid = rigid && std::abs(e[c][r] - (c == r ? 1.0f : 0.0f)) <= 1e-4f;
        if (rigid) return m;
        const glm::vec3 x = glm::normalize(a[0]);
        const glm::vec3 y = glm::normalize(a[1] - glm::dot(a[1], x) * x);
        glm::mat4 out(1.0f);
        out[0] = glm::vec4(x, 0.0f);
        out[1] = glm::vec4(y, 0.0f);
        out[2] = glm::vec4(glm::cross(x, y), 0.0f);
        out[3] = m[3];
        return out;
    };
    for (std::size_t j = 0; j < num_joints; ++j) {
        const int p = parents[j];
        if (p < 0) continue;
        const glm::mat4 Tp = rigid_frame(joint_to_world[p]);
        const glm::vec3 d = glm::vec3(glm::inverse(Tp) * joint_to_world[j][3]);
        const float L = glm::length(d);
        if (!(L > 0.0f)) continue;
        const glm::vec3 z = d / L;
        const glm::vec3 helper = std::abs(z.z) < 0.9f ? glm::vec3(0, 0, 1) : glm::vec3(1, 0, 0);
        const glm::vec3 x = glm::normalize(glm::cross(helper, z));
        const glm::vec3 y = glm::cross(z, x);
        glm::mat4 rotate(1.0f);
        rotate[0] = glm::vec4(x, 0.0f);
        rotate[1] = glm::vec4(y, 0.0f);
        rotate[2] = glm::vec4(z, 0.0f);
        glm::mat4 scale(1.0f);
        const float w = style.bone_widths.empty() ? style.bone_width : style.bone_widths[j];
        scale[0][0] = w;
        scale[1][1] = w;
        scale[2][2] = L;
        glm::mat4 translate(1.0f);
        translate[3] = glm::vec4(0.0f, 0.0f, 0.5f, 1.0f);
        const glm::mat4 model = Tp * rotate * scale * translate;
        draw_triangles(fb, cube.positions.data(), cube.normals.data(), nullptr, cube.faces.data(),
                       cube.positions.size() / 3, cube.faces.size() / 3, model, view, proj, s,
                       nullptr, TextureRGBA8{}, glm::vec3(1.0f));
    }

    // Joints: spheres, the selected one larger and in the highlight colour.
    const UnitMesh& sphere = unit_sphere();
    for (std::size_t j = 0; j < num_joints; ++j) {
        const bool selected = static_cast<int>(j) == style.selected_joint;
        const float r = (style.joint_radii.empty() ? style.joint_radius : style.joint_radii[j]) * (selected ? 1.4f : 1.0f);
        glm::mat4 model(r);
        model[3] = joint_to_world[j][3];
        s.base_color = selected ? style.selected_color : style.joint_color;
        draw_triangles(fb, sphere.positions.data(), sphere.normals.data(), nullptr,
                       sphere.faces.data(), sphere.positions.size() / 3, sphere.faces.size() / 3,
                       model, view, proj, s, nullptr, TextureRGBA8{}, glm::vec3(1.0f));
    }
}

}  // namespace pyskin
