#include "arkiosk/control/control.hpp"

#include <string>

#include "arkiosk/render/gl_context.hpp"
#include "arkiosk/render/model_depth_source.hpp"
#include "arkiosk/world/depth_map_io.hpp"

namespace arkiosk::control {

std::vector<physics::Vec3f> vertices_of(const render::Mesh& mesh) {
  return {mesh.positions.begin(), mesh.positions.end()};
}

physics::TriangleMesh triangle_mesh_of(const render::Mesh& mesh) {
  physics::TriangleMesh out;
  out.vertices.reserve(mesh.positions.size());
  for (const auto& p : mesh.positions) out.vertices.push_back(p.cast<double>());
  out.triangles.reserve(mesh.triangles());
  for (std::size_t i = 0; i + 2 < mesh.indices.size(); i += 3)
    out.triangles.push_back({mesh.indices[i], mesh.indices[i + 1], mesh.indices[i + 2]});
  return out;
}

std::vector<physics::RealModel> real_models_of(const render::Scene& scene) {
  std::vector<physics::RealModel> out;
  out.reserve(scene.real.size());
  for (const auto& o : scene.real) out.push_back({o.name, triangle_mesh_of(o.mesh), o.T_world_object});
  return out;
}

Vec3 centroid_of(const render::Mesh& mesh) {
  double volume = 0.0;
  Vec3 moment = Vec3::Zero();
  for (std::size_t i = 0; i + 2 < mesh.indices.size(); i += 3) {
    const Vec3 a = mesh.positions[mesh.indices[i]].cast<double>();
    const Vec3 b = mesh.positions[mesh.indices[i + 1]].cast<double>();
    const Vec3 c = mesh.positions[mesh.indices[i + 2]].cast<double>();
    const double v = a.dot(b.cross(c)) / 6.0;  // the tetrahedron (origin, a, b, c), signed
    volume += v;
    moment += v * (a + b + c) / 4.0;
  }
  const auto box = render::bounds(mesh);
  const double scale = box.isEmpty() ? 0.0 : box.sizes().cast<double>().prod();
  if (scale > 0.0 && volume > 1e-6 * scale) return moment / volume;
  return box.isEmpty() ? Vec3::Zero() : Vec3(box.center().cast<double>());
}

Result<const render::SceneObject*> find_virtual(const render::Scene& scene, std::string_view name) {
  std::string names;
  for (const auto& o : scene.virtual_objects) {
    if (o.name == name) return &o;
    names += (names.empty() ? "" : ", ") + ("'" + o.name + "'");
  }
  if (names.empty()) return fail(Errc::invalid_argument, "the scene has no virtual objects");
  return fail(Errc::invalid_argument, "no virtual object '" + std::string(name) + "' in the scene; it has " + names);
}

Result<physics::PointSet> point_set_of(const render::Mesh& mesh, physics::PointSet::Kind kind) {
  const auto v = vertices_of(mesh);
  switch (kind) {
    case physics::PointSet::Kind::bounding_box: return physics::PointSet::bounding_box(v);
    case physics::PointSet::Kind::vertices: return physics::PointSet::vertices(v);
    case physics::PointSet::Kind::hierarchy: return physics::PointSet::hierarchy(v);
  }
  return fail(Errc::invalid_argument, "unknown point set");
}

Result<DepthMap> scene_depth_map(const render::Scene& scene, const std::optional<std::filesystem::path>& file,
                                 std::string* how) {
  const auto read = [&](const std::filesystem::path& p, const char* what) -> Result<DepthMap> {
    auto d = world::read_depth_map(p);
    if (!d) return d;
    if (d->size.width != scene.size.width || d->size.height != scene.size.height) {
      return fail(Errc::invalid_argument, p.string() + ": the depth map is " + std::to_string(d->size.width) + "x" +
                                              std::to_string(d->size.height) + ", the scene's camera " +
                                              std::to_string(scene.size.width) + "x" +
                                              std::to_string(scene.size.height));
    }
    if (how) *how = std::string(what) + " " + p.string();
    return d;
  };
  if (file) return read(*file, "the depth map");
  if (scene.depth_map) return read(*scene.depth_map, "the scene's depth map");
  auto gl = render::HeadlessGl::create();
  if (!gl) return tl::unexpected(gl.error());
  auto source = render::ModelDepthSource::create(scene);
  if (!source) return tl::unexpected(source.error());
  world::DepthQuery q;
  q.T_world_camera = scene.T_world_camera;
  auto d = (*source)->depth(q);
  if (d && how) *how = "the registered models' artificial depth map (rendered on " + (*gl)->renderer() + ")";
  return d;
}

}  // namespace arkiosk::control
