// What the configuration asks of the rooms below runtime, which read none themselves.
#include "arkiosk/runtime/runtime.hpp"

#include <fmt/format.h>

#include "arkiosk/calib/stored.hpp"
#include "arkiosk/core/log.hpp"

namespace arkiosk::runtime {
namespace {

auto log() { return logger("field"); }

}  // namespace

// The configured collision test and gravity (settings' [physics] and [gravity]).
control::DropRequest drop_request(const render::Scene& scene, const Settings& settings) {
  control::DropRequest r;
  r.points = settings.physics_points;
  r.collision.tolerance_m = settings.physics_tolerance_m;
  r.collision.vote_fraction = settings.physics_vote_fraction;
  r.collision.out_of_view = settings.physics_out_of_view;
  const Vec3 g(settings.gravity_x, settings.gravity_y, settings.gravity_z);
  r.gravity.gravity_screen = physics::gravity_on_screen(settings.gravity_frame, g, scene.T_world_camera.linear());
  return r;
}

const render::SceneObject* real_object(const render::Scene& scene, const std::string& name) {
  for (const auto& o : scene.real)
    if (name.empty() || o.name == name) return &o;
  return nullptr;
}

Result<field::FieldCalibrationSetup> field_setup(const Settings& s, const render::Scene& scene) {
  field::FieldCalibrationSetup setup;
  setup.state_dir = s.state_dir;
  setup.pivot_poses = s.field_pivot_poses;
  setup.pivot.robust = true;  // in the field a glitch or a slipped tip must not spoil the pivot
  setup.registration.robust = true;  // nor a wrong touch the object's registration
  setup.distinct_deg = s.field_distinct_deg;
  auto board = calib::parse_board_size(s.field_board);
  if (!board) return tl::unexpected(board.error());
  setup.target.columns = board->first;
  setup.target.rows = board->second;
  setup.target.square_m = s.field_square_m;
  const render::SceneObject* object = real_object(scene, s.world_object);
  if (object == nullptr) return fail(Errc::not_found, fmt::format("the scene has no real object '{}'", s.world_object));
  setup.object = object->name;
  for (const auto& l : scene.landmarks) setup.landmarks.push_back({l.name, object->T_world_object.inverse() * l.p_world});
  // Where the tracker is in the room: the stored registration, else the scene's rig.
  auto store = StateStore::open(s.state_dir);
  if (!store) return tl::unexpected(store.error());
  if (auto stored = calib::load_transform(*store, calib::kTrackerToWorldState)) {
    setup.T_world_tracker = *stored;
  } else if (scene.rig) {
    setup.T_world_tracker = scene.rig->T_world_tracker;
    log()->info("no stored tracker registration ({}); using the scene's rig", stored.error().message);
  } else {
    log()->warn("no stored tracker registration and no rig in the scene: the tracker's frame is the world's");
  }
  return setup;
}

}  // namespace arkiosk::runtime
