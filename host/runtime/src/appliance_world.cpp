// The appliance's world: the calibration in use (restored from the state store at the
// start and after every accepted field calibration, restore or reset), where every
// object is, the pointer's real-time loop, the drops, and the menu's commands.
#include "appliance.hpp"

#include <thread>

#include "arkiosk/core/event_log.hpp"
#include "arkiosk/core/log.hpp"

namespace arkiosk::runtime {
namespace {

auto log() { return logger("run"); }

constexpr TimeNs kIncidentShownNs = 60'000'000'000;  // how long a set-aside calibration is said on screen

// The scene with the registered poses of its real objects.
render::Scene registered_scene(const render::Scene& scene, const field::CalibrationState& c) {
  render::Scene s = scene;
  for (std::size_t i = 0; i < s.real.size() && i < c.T_world_real.size(); ++i) s.real[i].T_world_object = c.T_world_real[i];
  return s;
}

}  // namespace

// The calibration from the store, and everything built on it: the compositor at the
// camera's intrinsics, the registered models' depth map, the real-time loop.
Status Appliance::reload_calibration() {
  if (!running_the_kiosk()) return field_calibration_view();
  world_.calibration = field::restore_calibration(*store_, world_.scene, size_, s_.camera_hfov_deg, s_.world_object);
  note_calibration();
  use_registered(registered_scene(world_.scene, world_.calibration));
  if (auto ok = add_meshes(); !ok) return ok;
  {
    const std::lock_guard lock(world_.loop_mutex);
    world_.loop = nullptr;
  }
  world_.interaction.reset();
  // On a thread of its own: the depth map renders on a headless GL context of its own,
  // which must not meet the display's current one.
  Status made;
  std::thread([&] {
    auto depth = control::scene_depth_map(world_.registered, std::nullopt);
    if (!depth) {
      made = tl::unexpected(depth.error());
      return;
    }
    world_.collision_depth = std::move(*depth);
  }).join();
  if (!made) return made;
  if (world_.calibration.tip_in_receiver) return start_manipulation();
  return {};
}

// The field menu draws from the scene's camera: the scene's intrinsics for its own
// emulated camera, else the nominal ones; it moves nothing.
Status Appliance::field_calibration_view() {
  world_.calibration.intrinsics =
      scene_camera_ ? world_.scene.intrinsics : field::nominal_intrinsics(size_, s_.camera_hfov_deg);
  use_registered(world_.scene);
  return add_meshes();
}

// The real objects' registered poses, where they stand until tracking moves them.
void Appliance::use_registered(render::Scene registered) {
  world_.registered = std::move(registered);
  world_.T_world_real.clear();
  for (const auto& o : world_.registered.real) world_.T_world_real.push_back(o.T_world_object);
}

// Where each item came from, for the log and the event stream; a document set aside is
// said on screen for a while: whoever is at the box should know that it runs on an
// older calibration.
void Appliance::note_calibration() {
  const field::CalibrationState& c = world_.calibration;
  for (const auto& note : c.notes) log()->info("calibration: {}", note);
  nlohmann::json incidents = nlohmann::json::array();
  for (const auto& incident : c.incidents) incidents.push_back(incident.screen);
  emit_event("calibration_in_use",
             {{"sources", c.sources}, {"all_stored", c.all_stored},
              {"pointer_tip_mm", c.tip_in_receiver ? nlohmann::json(1e3 * c.tip_in_receiver->norm()) : nlohmann::json()},
              {"incidents", incidents}});
  for (const auto& incident : c.incidents) {
    log()->error("calibration: {}", incident.log);
    world_.incident_lines.push_back(incident.screen);
    world_.incidents_until_ns = monotonic_ns() + kIncidentShownNs;
  }
}

// The pointer moving one virtual object: the real-time loop over the registered models'
// depth map, seen from the scene's camera, with the configured collision test and gravity.
Status Appliance::start_manipulation() {
  const field::CalibrationState& c = world_.calibration;
  render::SceneObject object = world_.scene.virtual_objects[world_.manipulated];
  object.T_world_object = world_.T_world_virtual[world_.manipulated];
  const control::DropRequest physics = drop_request(world_.registered, s_);
  control::ManipulationSetup setup;
  setup.tip_in_receiver = *c.tip_in_receiver;
  setup.T_world_tracker = c.T_world_tracker;
  setup.T_world_camera = world_.registered.T_world_camera;
  setup.collision = physics.collision;
  auto interaction = control::start_interaction(world_.registered, world_.collision_depth, object, setup,
                                                physics.points, physics.gravity.gravity_screen);
  if (!interaction) {
    log()->warn("manipulation off: {}", interaction.error().message);
    emit_event("manipulation_off", {{"reason", interaction.error().message}});
    return {};
  }
  world_.interaction = std::move(*interaction);
  {
    const std::lock_guard lock(world_.loop_mutex);  // the tracker's listener takes it for every report
    world_.loop = world_.interaction->loop.get();
  }
  const control::Interaction& in = *world_.interaction;
  log()->info("the pointer moves {} ({}), checked against {}", object.name, in.loop->stats().scheduling,
              in.world->describe());
  const Vec3& g = in.gravity_screen;
  emit_event("manipulation_on", {{"object", object.name}, {"scheduling", in.loop->stats().scheduling},
                                 {"world", in.world->describe()}, {"points", name_of(in.points->kind())},
                                 {"gravity_screen", {g.x(), g.y(), g.z()}}});
  return {};
}

void Appliance::carry_out(std::vector<field::MenuCommand> commands) {
  bool reload = false;
  for (const field::MenuCommand& c : commands) {
    log()->info("menu: {}", field::to_string(c));
    emit_event("menu_command", {{"command", field::to_string(c)}});
    if (std::holds_alternative<field::menu::Accept>(c) || std::holds_alternative<field::menu::RestoreLastGood>(c) ||
        std::holds_alternative<field::menu::FactoryReset>(c))
      reload = true;
    if (const auto* a = std::get_if<field::menu::Accept>(&c)) accepted_.emplace_back(to_string(a->flow));
    if (std::holds_alternative<field::menu::ExitMenu>(c)) menu_closed_ = !running_the_kiosk();
    if (!running_the_kiosk()) continue;  // the field menu draws no virtual objects: the modes and drops are the kiosk's
    if (const auto* o = std::get_if<field::menu::SetOcclusion>(&c)) {
      occlusion_ = o->mode;
      save_preferences();
    } else if (const auto* out = std::get_if<field::menu::SetOutput>(&c)) {
      output_ = out->mode;
      save_preferences();
    } else if (std::holds_alternative<field::menu::DropObjects>(c)) {
      start_drop();
    }
  }
  field_->carry_out(commands, *menu_);
  if (reload && running_the_kiosk()) {
    if (auto ok = reload_calibration(); !ok) {
      log()->error("calibration not reloaded: {}", ok.error().message);
      menu_->on_notice("Not in use yet: " + ok.error().message);
    }
  }
}

// Every virtual object but the pointer's falls to rest (paper, 6.2) on a thread of its own.
void Appliance::start_drop() {
  collect_drop(monotonic_ns());
  if (world_.drop) {
    menu_->on_notice("Already dropping");
    return;
  }
  control::DropRequest request = drop_request(world_.registered, s_);
  request.gravity.max_steps = 5000;
  std::vector<std::size_t> objects;
  std::vector<Transform> starts;
  for (std::size_t i = 0; i < world_.scene.virtual_objects.size(); ++i) {
    if (i == world_.manipulated && world_.interaction) continue;  // the real-time loop's own
    objects.push_back(i);
    starts.push_back(world_.T_world_virtual[i]);
  }
  // The world as it is now: a tracked real object has taken its model along, so its
  // depth map is rendered afresh (on the drop's thread).
  render::Scene now = world_.registered;
  bool moved = false;
  for (std::size_t i = 0; i < now.real.size(); ++i) {
    moved = moved || (now.real[i].T_rcv_object && !now.real[i].T_world_object.isApprox(world_.T_world_real[i]));
    now.real[i].T_world_object = world_.T_world_real[i];
  }
  if (moved) now.depth_map.reset();  // a depth-map file shows the world as it was
  world_.drop = std::make_unique<control::DropJob>(
      std::move(now), moved ? std::nullopt : std::optional<DepthMap>(world_.collision_depth), request, objects, starts);
  menu_->on_notice("Dropping...");
}

// A finished drop: its objects where they came to rest.
void Appliance::collect_drop(TimeNs now) {
  if (!world_.drop || !world_.drop->done()) return;
  for (const auto& [i, T] : world_.drop->rests()) world_.T_world_virtual[i] = T;
  for (const auto& line : world_.drop->lines()) log()->info("drop: {}", line);
  world_.drops.push_back(world_.drop->results());
  emit_event("drop_at_rest", {{"results", world_.drops.back()}, {"frame", frames_}});
  menu_->on_notice("Objects at rest");
  world_.drop.reset();
  snapshots_->on_rest(now);
}

// Where things are for this frame. The camera: its receiver's pose at the frame's time,
// through the mount. A real object carrying the object receiver takes its registered
// model along: the occlusion and the next drop's collision world follow it; without a
// report it stays at its last pose. The pointer's object: where the real-time loop has it.
void Appliance::place_objects(TimeNs now) {
  world_.T_world_camera = world_.scene.T_world_camera;
  world_.camera_tracked = false;
  world_.camera_ahead_ns = 0;
  if (!running_the_kiosk()) return;
  const field::CalibrationState& c = world_.calibration;
  if (c.T_rcv_camera) {
    if (auto T = receiver_at_frame(tracker::Receiver::camera, &world_.camera_ahead_ns)) {
      world_.T_world_camera = c.T_world_tracker * *T * *c.T_rcv_camera;
      world_.camera_tracked = true;
    }
  }
  const std::optional<Transform> object_receiver = receiver_at_frame(tracker::Receiver::object);
  world_.objects_tracked = object_receiver.has_value();
  if (object_receiver)
    for (std::size_t i = 0; i < world_.registered.real.size(); ++i)
      if (const auto& mount = world_.registered.real[i].T_rcv_object)
        world_.T_world_real[i] = render::tracked_pose(c.T_world_tracker, *object_receiver, *mount);
  control::ObjectPose pose;
  if (world_.interaction && world_.interaction->loop->latest(pose)) took_pointer_pose(pose, now);
  collect_drop(now);
}

// A pose new from the real-time loop (as the frame begins, or at its late sample).
void Appliance::took_pointer_pose(const control::ObjectPose& pose, TimeNs now) {
  world_.pointer_pose = pose;
  world_.T_world_virtual[world_.manipulated] = pose.T_world_object.transform();
  if (pose.held && pose.blocked) snapshots_->on_blocked(now);
}

}  // namespace arkiosk::runtime
