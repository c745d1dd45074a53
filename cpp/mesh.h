// Mesh: a triangle mesh from a Wavefront .obj file (positions and faces only), its
// area-weighted vertex normals, and an .obj writer for posed meshes.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

namespace pyskin {

struct Triangle {
    std::int32_t v[3];
};

struct Mesh {
    std::vector<glm::vec3> vertices;
    std::vector<Triangle> faces;  // zero-based, counter-clockwise seen from outside
};

// Parses `v` and `f` statements (faces as i, i/j, i//k or i/j/k, negative = relative;
// polygons fan-triangulated); skips other statements and comments. Throws ParseError.
Mesh load_obj(const std::string& path);

// Area-weighted vertex normals, normalised; a vertex used by no face (or only degenerate
// ones) gets (0, 0, 0).
void vertex_normals(const glm::vec3* vertices, std::size_t num_vertices, const Triangle* faces,
                    std::size_t num_faces, glm::vec3* out);

// Writes `v x y z` and 1-based `f a b c` lines. Throws std::runtime_error when the file
// cannot be written.
void save_obj(const std::string& path, const glm::vec3* vertices, std::size_t num_vertices,
              const Triangle* faces, std::size_t num_faces);

}  // namespace pyskin
