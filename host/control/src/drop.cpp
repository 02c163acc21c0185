// Drops (paper, 6.2): a scene's virtual object let go under gravity until it rests on
// the real surfaces, against the depth map or the registered models (FCL).
#include <cmath>

#include "arkiosk/control/control.hpp"
#include "arkiosk/core/transform_json.hpp"

namespace arkiosk::control {
namespace {

nlohmann::json vec_json(const Vec3& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); }

}  // namespace

Result<DropOutcome> drop_object(const render::Scene& scene, const DropRequest& request, const DepthMap* depth) {
  auto object = find_virtual(scene, request.object);
  if (!object) return tl::unexpected(object.error());
  const render::Mesh& mesh = (*object)->mesh;
  auto bounds = physics::bounds_of(vertices_of(mesh));
  if (!bounds) return tl::unexpected(Error{bounds.error().code, request.object + ": " + bounds.error().message});
  const physics::Body body{*bounds, centroid_of(mesh)};

  DropOutcome out;
  out.T_world_start = request.T_world_start.value_or((*object)->T_world_object);
  const Transform T_camera_world = scene.T_world_camera.inverse();
  const Transform T_camera_start = T_camera_world * out.T_world_start;

  Result<physics::SettleResult> settled = fail(Errc::invalid_argument, "");
  if (request.world == DropWorld::depth) {
    if (!depth) return fail(Errc::invalid_argument, "drop: the depth world needs a depth map");
    auto collider = physics::DepthCollider::create(scene.intrinsics, *depth);
    if (!collider) return tl::unexpected(collider.error());
    auto points = point_set_of(mesh, request.points);
    if (!points) return tl::unexpected(points.error());
    auto world = physics::DepthWorld::create(*collider, *points, request.collision);
    if (!world) return tl::unexpected(world.error());
    out.points = points->size();
    out.world = world->describe();
    settled = physics::settle(*world, body, T_camera_start, scene.intrinsics, request.gravity);
  } else {
    const auto real = real_models_of(scene);
    if (real.empty()) return fail(Errc::invalid_argument, "drop: the model world needs registered real objects");
    auto world = physics::ModelCollisionWorld::create(real, triangle_mesh_of(mesh), scene.T_world_camera);
    if (!world) return tl::unexpected(world.error());
    out.points = mesh.triangles();
    out.world = (*world)->describe();
    settled = physics::settle(**world, body, T_camera_start, scene.intrinsics, request.gravity);
  }
  if (!settled) return tl::unexpected(settled.error());
  out.result = *settled;
  out.T_world_rest = scene.T_world_camera * settled->T_camera_object;
  for (int i = 0; i < settled->contact_count; ++i) out.contacts_world[i] = scene.T_world_camera * settled->contacts_camera[i];
  out.gravity_world = scene.T_world_camera.linear() * settled->gravity_camera;
  return out;
}

nlohmann::json drop_json(const DropOutcome& o, const DropRequest& r) {
  nlohmann::json contacts = nlohmann::json::array();
  for (int i = 0; i < o.result.contact_count; ++i)
    contacts.push_back({{"world", vec_json(o.contacts_world[i])}, {"object", vec_json(o.result.contacts_object[i])}});
  return {{"object", r.object},
          {"world", name_of(r.world)},
          {"against", o.world},
          {"points", r.world == DropWorld::depth ? physics::to_string(r.points) : "mesh"},
          {"test_points", o.points},
          {"tolerance_m", r.world == DropWorld::depth ? nlohmann::json(r.collision.tolerance_m) : nlohmann::json()},
          {"stop", physics::to_string(o.result.stop)},
          {"reason", physics::describe(o.result.stop)},
          {"stable", o.result.stable},
          {"steps", o.result.steps},
          {"queries", o.result.queries},
          {"releases", o.result.releases},
          {"seconds", o.result.seconds},
          {"gravity_screen", vec_json(r.gravity.gravity_screen)},
          {"gravity_world", vec_json(o.gravity_world)},
          {"start_pose_in_world", transform_json(o.T_world_start)},
          {"pose_in_world", transform_json(o.T_world_rest)},
          {"contacts", contacts}};
}

}  // namespace arkiosk::control
