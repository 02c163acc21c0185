#include "arkiosk/app/drop_command.hpp"

#include <cmath>
#include <iostream>
#include <memory>
#include <numbers>
#include <vector>

#include <fmt/format.h>

#include "arkiosk/app/enum_option.hpp"
#include "arkiosk/runtime/runtime.hpp"
#include "arkiosk/core/log.hpp"
#include "arkiosk/core/transform_json.hpp"
#include "arkiosk/physics/model_world.hpp"

namespace arkiosk::app {
namespace {

auto log() { return logger("drop"); }

}  // namespace

namespace {

void log_outcome(const std::string& object, const DropOutcome& o) {
  const auto& res = o.result;
  const Vec3& p = o.T_world_rest.translation();
  log()->info("{}: {} after {} steps ({} queries, {:.1f} ms): {}", object, physics::to_string(res.stop), res.steps,
              res.queries, res.seconds * 1e3, physics::describe(res.stop));
  log()->info("{}: at ({:.4f}, {:.4f}, {:.4f}) m in the world, {} contact(s){}", object, p.x(), p.y(), p.z(),
              res.contact_count, res.stable ? ", stable" : "");
  for (int i = 0; i < res.contact_count; ++i) {
    const Vec3& c = o.contacts_world[i];
    log()->info("  contact {}: ({:.4f}, {:.4f}, {:.4f}) m", i + 1, c.x(), c.y(), c.z());
  }
}

}  // namespace

Result<nlohmann::json> drop_all(const std::string& name, const Settings& settings,
                                const std::optional<Vec3>& gravity_world) {
  auto scene = render::load_named_scene(name, scenes_dir());
  if (!scene) return tl::unexpected(scene.error());
  DropRequest r = runtime::drop_request(*scene, settings);
  if (gravity_world) {
    r.gravity.gravity_screen =
        physics::gravity_on_screen(physics::GravityFrame::world, *gravity_world, scene->T_world_camera.linear());
  }
  r.gravity.max_steps = 5000;
  std::string how;
  auto depth = control::scene_depth_map(*scene, std::nullopt, &how);
  if (!depth) return tl::unexpected(depth.error());
  log()->info("depth: {}", how);
  nlohmann::json out = nlohmann::json::object();
  for (const auto& object : scene->virtual_objects) {
    r.object = object.name;
    r.T_world_start.reset();
    auto o = drop_object(*scene, r, &*depth);
    if (!o) return tl::unexpected(Error{o.error().code, name + ": " + object.name + ": " + o.error().message});
    if (o->result.stop == physics::SettleStop::starts_in_collision) {
      log()->info("{}: not dropped: where it stands, the depth map already has a real surface in front of it (the "
                  "space a real object hides counts as solid)",
                  object.name);
    } else {
      log_outcome(object.name, *o);
    }
    out[object.name] = drop_json(*o, r);
  }
  return out;
}

namespace {

struct DropArgs {
  std::string scene, object, depth_map;
  DropWorld world = DropWorld::depth;
  std::optional<physics::PointSet::Kind> points;
  std::optional<double> tolerance_m;
  std::vector<double> gravity, gravity_world, at, turn_deg;
  int max_steps = 20000;
  bool json = false;
};

Result<Vec3> three(const std::vector<double>& v, const char* option) {
  if (v.size() != 3 || !std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2]))
    return fail(Errc::invalid_argument, fmt::format("{} takes three finite numbers: x,y,z", option));
  return Vec3(v[0], v[1], v[2]);
}

// A direction: three finite numbers, not all zero, of a finite length.
Result<Vec3> direction(const std::vector<double>& v, const char* option) {
  auto d = three(v, option);
  if (d && !(d->norm() > 0.0 && std::isfinite(d->norm())))
    return fail(Errc::invalid_argument, fmt::format("{} must be a direction: not all zero, of a finite length", option));
  return d;
}

// The command line's collision test and gravity over the configured ones.
Status apply_options(const DropArgs& a, const render::Scene& scene, DropRequest& r) {
  r.object = a.object;
  r.world = a.world;
  if (r.world == DropWorld::model) {  // options of the depth test mean nothing to the models
    for (const auto& [given, name] : {std::pair{a.points.has_value(), "--points"}, {a.tolerance_m.has_value(), "--tolerance"},
                                      {!a.depth_map.empty(), "--depth-map"}}) {
      if (given) return fail(Errc::invalid_argument, std::string(name) + " is for the depth world, not --world model");
    }
  }
  r.points = a.points.value_or(r.points);
  if (a.tolerance_m) {
    if (!std::isfinite(*a.tolerance_m))
      return fail(Errc::invalid_argument, "--tolerance must be a finite number of metres from 0 to 1");
    r.collision.tolerance_m = *a.tolerance_m;
  }
  if (auto ok = physics::check_options(r.collision); !ok) return ok;
  if (!a.gravity.empty()) {
    auto g = direction(a.gravity, "--gravity");
    if (!g) return tl::unexpected(g.error());
    r.gravity.gravity_screen = *g;
  }
  if (!a.gravity_world.empty()) {  // the world's down carried into screen space
    auto g = direction(a.gravity_world, "--gravity-world");
    if (!g) return tl::unexpected(g.error());
    r.gravity.gravity_screen = physics::gravity_on_screen(physics::GravityFrame::world, *g, scene.T_world_camera.linear());
  }
  r.gravity.max_steps = a.max_steps;
  return physics::check_options(r.gravity);
}

// Where the object starts: the scene's pose, moved by --at and turned by --turn.
Result<Transform> start_pose(const DropArgs& a, const render::Scene& scene) {
  auto object = control::find_virtual(scene, a.object);
  if (!object) return fail(object.error().code, a.scene + ": " + object.error().message);
  Transform start = (*object)->T_world_object;
  if (!a.at.empty()) {
    auto at = three(a.at, "--at");
    if (!at) return tl::unexpected(at.error());
    start.translation() = *at;
  }
  if (!a.turn_deg.empty()) {
    auto turn = three(a.turn_deg, "--turn");
    if (!turn) return tl::unexpected(turn.error());
    start.linear() = rotation_from_rotvec(*turn * (std::numbers::pi / 180.0)) * start.linear();
  }
  return start;
}

int command_drop(const DropArgs& a, const Settings& settings) {
  const auto failed = [](const Error& e) {
    log()->error("{}", e.message);
    return 1;
  };
  auto scene = render::load_named_scene(a.scene, scenes_dir());
  if (!scene) return failed(scene.error());
  DropRequest r = runtime::drop_request(*scene, settings);
  if (auto ok = apply_options(a, *scene, r); !ok) return failed(ok.error());
  auto start = start_pose(a, *scene);
  if (!start) return failed(start.error());
  r.T_world_start = *start;
  std::optional<DepthMap> depth;
  if (r.world == DropWorld::depth) {
    std::string how;
    auto d = control::scene_depth_map(*scene, a.depth_map.empty() ? std::nullopt : std::optional<std::filesystem::path>(a.depth_map), &how);
    if (!d) return failed(d.error());
    log()->info("depth: {}", how);
    depth = std::move(*d);
  }
  auto o = drop_object(*scene, r, depth ? &*depth : nullptr);
  if (!o) return failed({o.error().code, a.scene + ": " + o.error().message});
  log_outcome(a.object, *o);
  if (a.json) std::cout << drop_json(*o, r).dump(2) << "\n";
  return 0;
}

}  // namespace

void add_drop_command(CLI::App& app, const std::function<void(CLI::App*, Action)>& set_action) {
  auto a = std::make_shared<DropArgs>();
  auto* d = app.add_subcommand("drop", "let a virtual object fall under gravity until it rests on real surfaces");
  d->add_option("--scene", a->scene, "the scene file (JSON), or table, doorway or wall")->required();
  d->add_option("--object", a->object, "the virtual object to drop, by name")->required();
  auto* g = d->add_option("--gravity", a->gravity,
                           "gravity in screen space: x right, y down, z into the screen (default: gravity.*)")
                ->delimiter(',')
                ->expected(3);
  d->add_option("--gravity-world", a->gravity_world, "gravity in the scene's world frame instead, e.g. 0,0,-1")
      ->delimiter(',')
      ->expected(3)
      ->excludes(g);
  add_enum_option(*d, "--world", a->world, "what the object falls onto: the depth map or the registered models (FCL)");
  add_enum_option(*d, "--points", a->points, "depth world: the test points (default: physics.points)");
  d->add_option("--tolerance", a->tolerance_m, "depth world: the collision tolerance, metres (default: physics.tolerance_m)")
      ->check(CLI::Range(0.0, 1.0));
  d->add_option("--depth-map", a->depth_map,
                "depth world: this map (default: the scene's, else rendered from its real objects)");
  d->add_option("--at", a->at, "start here (world, metres) instead of the scene's position")->delimiter(',')->expected(3);
  d->add_option("--turn", a->turn_deg, "turn the start by this rotation vector (world, degrees)")
      ->delimiter(',')
      ->expected(3);
  d->add_option("--max-steps", a->max_steps, "stop after this many steps")->check(CLI::Range(1, 10000000));
  d->add_flag("--json", a->json, "print the result as JSON on stdout");
  set_action(d, [a](const Settings& s) { return command_drop(*a, s); });
}

}  // namespace arkiosk::app
