#include "arkiosk/render/mesh.hpp"

#include <cmath>
#include <numbers>

#include <tiny_obj_loader.h>

namespace arkiosk::render {

Mesh make_box(const Vec3& size) {
  Mesh m;
  const Eigen::Vector3f h = (0.5 * size).cast<float>();
  // Six faces, four vertices each, so every face has its own normal.
  for (int axis = 0; axis < 3; ++axis) {
    for (int sign = -1; sign <= 1; sign += 2) {
      Eigen::Vector3f n = Eigen::Vector3f::Zero();
      n[axis] = static_cast<float>(sign);
      const int a = (axis + 1) % 3, b = (axis + 2) % 3;
      const auto base = static_cast<std::uint32_t>(m.positions.size());
      const float corners[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
      for (const auto& c : corners) {
        Eigen::Vector3f p;
        p[axis] = static_cast<float>(sign) * h[axis];
        p[a] = c[0] * h[a];
        p[b] = c[1] * h[b];
        m.positions.push_back(p);
        m.normals.push_back(n);
      }
      // (a, b, axis) is right-handed, so 0-1-2 winds counter-clockwise seen from +axis.
      const std::uint32_t order[2][6] = {{0, 1, 2, 0, 2, 3}, {0, 2, 1, 0, 3, 2}};
      for (std::uint32_t i : order[sign > 0 ? 0 : 1]) m.indices.push_back(base + i);
    }
  }
  return m;
}

Mesh make_sphere(double radius, int rings, int segments) {
  Mesh m;
  for (int r = 0; r <= rings; ++r) {
    const double theta = std::numbers::pi * r / rings;
    for (int s = 0; s <= segments; ++s) {
      const double phi = 2.0 * std::numbers::pi * s / segments;
      const Eigen::Vector3f n(static_cast<float>(std::sin(theta) * std::cos(phi)),
                              static_cast<float>(std::sin(theta) * std::sin(phi)),
                              static_cast<float>(std::cos(theta)));
      m.normals.push_back(n);
      m.positions.push_back(n * static_cast<float>(radius));
    }
  }
  const auto stride = static_cast<std::uint32_t>(segments + 1);
  for (std::uint32_t r = 0; r < static_cast<std::uint32_t>(rings); ++r)
    for (std::uint32_t s = 0; s < static_cast<std::uint32_t>(segments); ++s) {
      const std::uint32_t a = r * stride + s, b = a + stride;
      for (std::uint32_t i : {a, b, a + 1, a + 1, b, b + 1}) m.indices.push_back(i);
    }
  return m;
}

Result<Mesh> load_obj(const std::filesystem::path& path, double metres_per_unit) {
  tinyobj::ObjReaderConfig config;
  config.triangulate = true;
  config.vertex_color = false;
  config.mtl_search_path = path.parent_path().string();
  tinyobj::ObjReader reader;
  if (!reader.ParseFromFile(path.string(), config)) {
    return fail(reader.Error().find("Cannot open") != std::string::npos ? Errc::not_found : Errc::parse,
                path.string() + ": " + (reader.Error().empty() ? "not a Wavefront OBJ file" : reader.Error()));
  }
  const auto& attrib = reader.GetAttrib();
  Mesh m;
  for (const auto& shape : reader.GetShapes()) {
    for (const auto& index : shape.mesh.indices) {
      const auto v = static_cast<std::size_t>(index.vertex_index);
      if (index.vertex_index < 0 || 3 * v + 2 >= attrib.vertices.size()) {
        return fail(Errc::parse, path.string() + ": a face refers to a vertex that does not exist");
      }
      const Eigen::Vector3f p(attrib.vertices[3 * v], attrib.vertices[3 * v + 1], attrib.vertices[3 * v + 2]);
      if (!p.allFinite()) return fail(Errc::parse, path.string() + ": a vertex is not finite");
      m.positions.push_back(p * static_cast<float>(metres_per_unit));
      m.indices.push_back(static_cast<std::uint32_t>(m.indices.size()));
    }
  }
  if (m.indices.size() < 3) return fail(Errc::parse, path.string() + ": holds no triangles");
  // Flat normals per triangle: the OBJ's own normals are optional and often missing.
  m.normals.resize(m.positions.size());
  for (std::size_t t = 0; t + 2 < m.positions.size(); t += 3) {
    Eigen::Vector3f n = (m.positions[t + 1] - m.positions[t]).cross(m.positions[t + 2] - m.positions[t]);
    n = n.norm() > 0 ? n.normalized() : Eigen::Vector3f::UnitZ();
    m.normals[t] = m.normals[t + 1] = m.normals[t + 2] = n;
  }
  return m;
}

}  // namespace arkiosk::render
