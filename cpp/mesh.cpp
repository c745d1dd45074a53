#include "mesh.h"

#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <stdexcept>

#include <glm/geometric.hpp>

#include "text_reader.h"

namespace pyskin {

namespace {

bool is_word(std::string_view s) {
    for (unsigned char c : s)
        if (!(std::isalnum(c) || c == '_')) return false;
    return true;
}

// One face corner "i", "i/j", "i//k" or "i/j/k": returns the zero-based vertex index.
std::int32_t corner_index(const TextReader& in, std::string_view corner, std::size_t num_vertices) {
    std::string_view first = corner.substr(0, corner.find('/'));
    if (corner.find('/') != std::string_view::npos) {
        std::string_view rest = corner.substr(first.size() + 1);
        std::size_t slash = rest.find('/');
        std::string_view vt = rest.substr(0, slash);
        if (vt.empty() && slash == std::string_view::npos)  // "i/" is none of the four forms
            in.fail("malformed face corner " + TextReader::quote(corner) + " (use i, i/j, i//k or i/j/k)");
        if (!vt.empty()) in.to_int(vt, "a texture index");
        if (slash != std::string_view::npos) {
            std::string_view vn = rest.substr(slash + 1);
            if (vn.empty() || vn.find('/') != std::string_view::npos)
                in.fail("malformed face corner " + TextReader::quote(corner) + " (use i, i/j, i//k or i/j/k)");
            in.to_int(vn, "a normal index");
        }
    }
    const long long i = in.to_int(first, "a face index");
    const long long n = static_cast<long long>(num_vertices);
    if (i == 0) in.fail("face index 0 is invalid (indices start at 1, or are negative to count back)");
    const long long zero_based = i > 0 ? i - 1 : n + i;
    if (zero_based < 0 || zero_based >= n)
        in.fail("face index " + std::to_string(i) + " is out of range (" + std::to_string(n) + " vertices defined so far)");
    return static_cast<std::int32_t>(zero_based);
}

}  // namespace

Mesh load_obj(const std::string& path) {
    TextReader in(path);
    Mesh mesh;
    std::vector<std::int32_t> corners;
    while (in.next_line()) {
        const auto& t = in.tokens();
        const std::string_view kw = t[0];
        if (kw == "v") {
            if (t.size() != 4 && t.size() != 5)
                in.fail("a vertex needs 3 coordinates (x y z, optionally w), got " + std::to_string(t.size() - 1));
            if (mesh.vertices.size() >= static_cast<std::size_t>(INT32_MAX)) in.fail("too many vertices");
            mesh.vertices.emplace_back(in.to_float(t[1], "x"), in.to_float(t[2], "y"), in.to_float(t[3], "z"));
            if (t.size() == 5) in.to_float(t[4], "w");
        } else if (kw == "f") {
            if (t.size() < 4) in.fail("a face needs at least 3 vertices, got " + std::to_string(t.size() - 1));
            corners.clear();
            for (std::size_t k = 1; k < t.size(); ++k) corners.push_back(corner_index(in, t[k], mesh.vertices.size()));
            for (std::size_t k = 1; k + 1 < corners.size(); ++k)
                mesh.faces.push_back(Triangle{{corners[0], corners[k], corners[k + 1]}});
        } else if (!is_word(kw)) {
            in.fail("not an OBJ statement: " + TextReader::quote(kw) + " (is this a text .obj file?)");
        }
        // Other statements (vn, vt, o, g, s, usemtl, mtllib, l, p, ...) are skipped.
    }
    if (mesh.vertices.empty()) in.fail_file("no vertices (`v x y z` lines) in the file");
    return mesh;
}

void vertex_normals(const glm::vec3* v, std::size_t num_vertices, const Triangle* f, std::size_t num_faces,
                    glm::vec3* out) {
    for (std::size_t i = 0; i < num_vertices; ++i) out[i] = glm::vec3(0.0f);
    for (std::size_t i = 0; i < num_faces; ++i) {
        const glm::vec3& a = v[f[i].v[0]];
        const glm::vec3 n = glm::cross(v[f[i].v[1]] - a, v[f[i].v[2]] - a);
        for (int k = 0; k < 3; ++k) out[f[i].v[k]] += n;
    }
    for (std::size_t i = 0; i < num_vertices; ++i) {
        const float len = glm::length(out[i]);
        out[i] = len > 0.0f ? out[i] / len : glm::vec3(0.0f);
    }
}

void save_obj(const std::string& path, const glm::vec3* v, std::size_t num_vertices, const Triangle* f,
              std::size_t num_faces) {
    std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(path.c_str(), "wb"), std::fclose);
    if (!file) throw std::runtime_error("cannot open " + path + " for writing");
    for (std::size_t i = 0; i < num_vertices; ++i)
        std::fprintf(file.get(), "v %.9g %.9g %.9g\n", v[i].x, v[i].y, v[i].z);
    for (std::size_t i = 0; i < num_faces; ++i)
        std::fprintf(file.get(), "f %d %d %d\n", f[i].v[0] + 1, f[i].v[1] + 1, f[i].v[2] + 1);
    if (std::fflush(file.get()) != 0 || std::ferror(file.get())) throw std::runtime_error("error while writing " + path);
}

}  // namespace pyskin
