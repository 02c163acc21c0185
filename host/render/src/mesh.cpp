#include "arkiosk/render/mesh.hpp"

#include <array>
#include <cmath>
#include <map>
#include <numbers>
#include <string>

#include <tiny_obj_loader.h>

namespace arkiosk::render {

namespace {

// Vertex ids with coincident positions (to 1 micrometre) merged: meshes duplicate a
// vertex per face for flat normals, and the topology must not see those seams.
std::vector<std::uint32_t> welded_ids(const Mesh& mesh) {
  std::map<std::array<long long, 3>, std::uint32_t> first;
  std::vector<std::uint32_t> ids(mesh.positions.size());
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    const auto& p = mesh.positions[i];
    const std::array<long long, 3> key = {std::llround(p.x() * 1e6), std::llround(p.y() * 1e6),
                                          std::llround(p.z() * 1e6)};
    ids[i] = first.try_emplace(key, static_cast<std::uint32_t>(i)).first->second;
  }
  return ids;
}

struct EdgeUse {
  std::vector<std::size_t> triangles;
  int forward = 0, backward = 0;  // how often it runs low -> high id, and high -> low
};

// Every welded edge of every non-degenerate triangle, keyed by (low id, high id).
std::map<std::pair<std::uint32_t, std::uint32_t>, EdgeUse> edge_uses(const Mesh& mesh,
                                                                     const std::vector<std::uint32_t>& ids) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, EdgeUse> edges;
  for (std::size_t t = 0; t < mesh.triangles(); ++t) {
    const std::uint32_t v[3] = {ids[mesh.indices[3 * t]], ids[mesh.indices[3 * t + 1]], ids[mesh.indices[3 * t + 2]]};
    if (v[0] == v[1] || v[1] == v[2] || v[0] == v[2]) continue;
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = v[k], b = v[(k + 1) % 3];
      EdgeUse& e = edges[{std::min(a, b), std::max(a, b)}];
      e.triangles.push_back(t);
      (a < b ? e.forward : e.backward) += 1;
    }
  }
  return edges;
}

Eigen::Vector3f face_normal(const Mesh& mesh, std::size_t t) {
  const auto& p = mesh.positions;
  const auto& i = mesh.indices;
  const Eigen::Vector3f n = (p[i[3 * t + 1]] - p[i[3 * t]]).cross(p[i[3 * t + 2]] - p[i[3 * t]]);
  return n.norm() > 0 ? Eigen::Vector3f(n.normalized()) : Eigen::Vector3f::Zero();
}

// Every welded edge shared by exactly two triangles running along it opposite ways.
bool consistently_wound_and_closed(const Mesh& mesh) {
  const auto edges = edge_uses(mesh, welded_ids(mesh));
  if (edges.empty()) return false;
  for (const auto& [key, use] : edges)
    if (use.forward != 1 || use.backward != 1) return false;
  return true;
}

// By the divergence theorem: positive when the triangles wind counter-clockwise outside.
double signed_volume(const Mesh& mesh) {
  double v = 0;
  for (std::size_t t = 0; t < mesh.triangles(); ++t) {
    const Vec3 a = mesh.positions[mesh.indices[3 * t]].cast<double>();
    const Vec3 b = mesh.positions[mesh.indices[3 * t + 1]].cast<double>();
    const Vec3 c = mesh.positions[mesh.indices[3 * t + 2]].cast<double>();
    v += a.dot(b.cross(c)) / 6.0;
  }
  return v;
}

}  // namespace

bool is_closed(const Mesh& mesh) { return consistently_wound_and_closed(mesh) && signed_volume(mesh) > 0; }

std::vector<std::uint32_t> feature_edges(const Mesh& mesh, double crease_deg) {
  const float cos_crease = static_cast<float>(std::cos(crease_deg * std::numbers::pi / 180.0));
  std::vector<std::uint32_t> lines;
  for (const auto& [key, use] : edge_uses(mesh, welded_ids(mesh))) {
    const bool feature = use.triangles.size() != 2 ||
                         face_normal(mesh, use.triangles[0]).dot(face_normal(mesh, use.triangles[1])) < cos_crease;
    if (feature) lines.insert(lines.end(), {key.first, key.second});
  }
  return lines;
}

Eigen::AlignedBox3f bounds(const Mesh& mesh) {
  Eigen::AlignedBox3f box;  // empty
  for (const auto& p : mesh.positions) box.extend(p);
  return box;
}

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
  m.closed = true;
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
  m.closed = true;
  return m;
}

Result<Material> material_from_name(std::string_view name) {
  static constexpr std::pair<std::string_view, Material> kNames[] = {
      {"plain", Material::plain}, {"wood", Material::wood}, {"tiles", Material::tiles},
      {"plaster", Material::plaster}, {"fabric", Material::fabric}};
  for (const auto& [n, m] : kNames)
    if (n == name) return m;
  return fail(Errc::parse, "material '" + std::string(name) + "': one of plain, wood, tiles, plaster, fabric");
}

Mesh combine(const std::vector<std::pair<Mesh, Transform>>& parts) {
  Mesh m;
  m.closed = !parts.empty();
  for (const auto& [part, T] : parts) {
    const auto base = static_cast<std::uint32_t>(m.positions.size());
    const Eigen::Matrix3f R = T.linear().cast<float>();
    const Eigen::Vector3f t = T.translation().cast<float>();
    for (const auto& p : part.positions) m.positions.push_back(R * p + t);
    for (const auto& n : part.normals) m.normals.push_back(R * n);
    for (std::uint32_t i : part.indices) m.indices.push_back(base + i);
    m.closed = m.closed && part.closed;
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
  // A closed model wound clockwise throughout is turned right side out, so that culling
  // and the normals below see its outside.
  if (consistently_wound_and_closed(m) && signed_volume(m) < 0) {
    for (std::size_t t = 0; t + 2 < m.positions.size(); t += 3) std::swap(m.positions[t + 1], m.positions[t + 2]);
  }
  // Flat normals per triangle: the OBJ's own normals are optional and often missing.
  m.normals.resize(m.positions.size());
  for (std::size_t t = 0; t + 2 < m.positions.size(); t += 3) {
    Eigen::Vector3f n = (m.positions[t + 1] - m.positions[t]).cross(m.positions[t + 2] - m.positions[t]);
    n = n.norm() > 0 ? n.normalized() : Eigen::Vector3f::UnitZ();
    m.normals[t] = m.normals[t + 1] = m.normals[t + 2] = n;
  }
  m.closed = is_closed(m);  // only then may the renderer cull its back faces
  return m;
}

}  // namespace arkiosk::render
