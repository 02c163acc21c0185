#pragma once
// Triangle meshes on the CPU: the real objects' registered models and the virtual
// objects, in their own frame, metres.
#include <cstdint>
#include <filesystem>
#include <string_view>
#include <utility>
#include <vector>

#include "arkiosk/core/error.hpp"
#include "arkiosk/core/transform.hpp"

namespace arkiosk::render {

// A surface's look, made procedurally from the object-space position in the shader (no
// image files): rooms that look like rooms, not flat colours.
enum class Material { plain, wood, tiles, plaster, fabric };
Result<Material> material_from_name(std::string_view name);  // "plain", "wood", ...

struct Mesh {
  std::vector<Eigen::Vector3f> positions;
  std::vector<Eigen::Vector3f> normals;  // one per position
  std::vector<std::uint32_t> indices;    // three per triangle, counter-clockwise outside
  // Closed and consistently wound (see is_closed): the renderer may cull back faces,
  // which halves the triangles a software rasteriser sets up.
  bool closed = false;
  std::size_t triangles() const { return indices.size() / 3; }
};

// True when, with vertices at the same position welded, every edge of a non-degenerate
// triangle is shared by exactly two triangles that run along it in opposite directions,
// and the enclosed volume is positive (the triangles face outwards).
bool is_closed(const Mesh& mesh);

// The edges a wireframe shows: boundary edges, and edges where the two faces meet at
// more than `crease_deg` (a box gives its 12 edges, not its face diagonals). Index
// pairs into mesh.positions, for GL_LINES.
std::vector<std::uint32_t> feature_edges(const Mesh& mesh, double crease_deg = 30.0);

// The axis-aligned bounds of the positions, in the mesh's own frame.
Eigen::AlignedBox3f bounds(const Mesh& mesh);

// An axis-aligned box centred on the origin with the given full extents.
Mesh make_box(const Vec3& size);
// A sphere of `radius`, subdivided into `rings` x `segments` (2 * rings * segments triangles).
Mesh make_sphere(double radius, int rings, int segments);

// One mesh of several, each placed by T_whole_part: furniture from boxes. The result is
// closed when every part is.
Mesh combine(const std::vector<std::pair<Mesh, Transform>>& parts);

// Loads an OBJ (tinyobjloader), triangulated, in `metres_per_unit`; a closed model wound
// inside out is turned right side out. Fails naming the file
// on a missing file, a parse error or a mesh without triangles.
Result<Mesh> load_obj(const std::filesystem::path& path, double metres_per_unit = 1.0);

}  // namespace arkiosk::render
