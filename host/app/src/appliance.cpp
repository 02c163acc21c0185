#include "arkiosk/app/appliance.hpp"

#include <atomic>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <optional>
#include <thread>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <nlohmann/json.hpp>

#include "arkiosk/app/calibration_state.hpp"
#include "arkiosk/app/camera_commands.hpp"
#include "arkiosk/app/device_watch.hpp"
#include "arkiosk/app/drop_command.hpp"
#include "arkiosk/app/field_calibration.hpp"
#include "arkiosk/app/field_command.hpp"
#include "arkiosk/app/inbox.hpp"
#include "arkiosk/app/menu_drawing.hpp"
#include "arkiosk/app/menu_events.hpp"
#include "arkiosk/app/render_commands.hpp"
#include "arkiosk/app/service_notify.hpp"
#include "arkiosk/app/settings.hpp"
#include "arkiosk/app/snapshots.hpp"
#include "arkiosk/app/test_emulation.hpp"
#include "arkiosk/control/control.hpp"
#include "arkiosk/core/event_log.hpp"
#include "arkiosk/core/log.hpp"
#include "arkiosk/core/test_hooks.hpp"
#include "arkiosk/core/transform_json.hpp"
#include "arkiosk/gpio/buttons.hpp"
#include "arkiosk/physics/collision_world.hpp"
#include "arkiosk/render/compositor.hpp"
#include "arkiosk/render/model_depth_source.hpp"
#include "arkiosk/render/text_overlay.hpp"
#include "arkiosk/tracker/stream.hpp"

namespace arkiosk::app {
namespace {

using control::DropJob;
using control::Interaction;
using control::LoopStats;
using control::ObjectPose;
using control::PointerSample;
using control::RealtimeLoop;

auto log() { return logger("run"); }

constexpr TimeNs kFrameWaitNs = 100'000'000;     // a stop is seen within this while the camera runs
// A camera that gives no frame for a while is said to have stalled, on screen and in the
// log, while the last frame stays up; one silent much longer is lost and opened again.
constexpr TimeNs kCameraStallNs = 1'000'000'000;
constexpr TimeNs kCameraLostNs = 5'000'000'000;
constexpr TimeNs kIncidentShownNs = 60'000'000'000;  // how long a set-aside calibration is said on screen
constexpr std::string_view kPreferencesState = "preferences";

struct RunRequest {
  std::string camera;  // a camera source (open_camera_source); default camera.source
  double max_s = 0;    // 0: until a signal
  DisplayChoice display;
  TestEmulation emulation;  // test only
  std::vector<std::string> snapshots;  // NAME=TRIGGER specs (app/snapshots.hpp)
  std::string snapshot_dir = ".";
  bool exit_after_snapshots = false;
  double stall_realtime_at_s = 0;  // test only: the real-time loop hangs this long after the start
};

std::atomic<bool> stop_requested{false};
extern "C" void on_run_stop_signal(int) { stop_requested = true; }

// Runs `fn` on a thread of its own and waits: what renders on a headless GL context of
// its own (the registered models' depth map) must not meet the display's current one.
template <class Fn>
auto off_this_thread(Fn fn) -> decltype(fn()) {
  std::optional<decltype(fn())> out;
  std::thread([&] { out.emplace(fn()); }).join();
  return std::move(*out);
}

// The scene with the registered poses of its real objects.
render::Scene registered_scene(const render::Scene& scene, const CalibrationState& c) {
  render::Scene s = scene;
  for (std::size_t i = 0; i < s.real.size() && i < c.T_world_real.size(); ++i) s.real[i].T_world_object = c.T_world_real[i];
  return s;
}

// The pointer moving `object`: the real-time loop over the registered models' depth map,
// seen from the scene's camera, with the configured collision test and gravity.
Result<std::unique_ptr<Interaction>> start_pointer(const render::Scene& scene, const DepthMap& depth,
                                                   const render::SceneObject& object, const CalibrationState& c,
                                                   const Settings& s) {
  const DropRequest physics = drop_request(scene, s);
  control::ManipulationSetup setup;
  setup.tip_in_receiver = *c.tip_in_receiver;
  setup.T_world_tracker = c.T_world_tracker;
  setup.T_world_camera = scene.T_world_camera;
  setup.collision = physics.collision;
  return control::start_interaction(scene, depth, object, setup, physics.points, physics.gravity.gravity_screen);
}

class Appliance {
 public:
  Appliance(const RunRequest& r, const Settings& s) : request_(r), s_(s) {}
  int run();

 private:
  int failed(const Error& e) {
    log()->error("{}", e.message);
    return 1;
  }
  Status set_up();
  void watch_devices(TimeNs now);
  void next_frame(TimeNs now);
  void carry_out(std::vector<MenuCommand> commands);
  Status reload_calibration();
  void update_status(TimeNs now);
  void log_status(TimeNs now);
  Status draw(TimeNs now);
  std::optional<Transform> receiver_at_frame(tracker::Receiver receiver, TimeNs* ahead_ns = nullptr) const;
  void take_snapshots(TimeNs now);
  void collect_drop(TimeNs now);
  void save_preferences();
  void feed_watchdog(TimeNs now);

  RunRequest request_;
  Settings s_;
  ImageSize size_;
  render::Scene scene_;      // as the scene file has it
  render::Scene registered_; // with the calibration's real poses
  std::optional<StateStore> store_;
  CalibrationState calibration_;
  DepthMap collision_depth_;  // the registered models from the scene's camera
  std::size_t manipulated_ = 0;
  std::vector<Transform> T_world_virtual_;  // where each virtual object is now
  std::vector<Transform> T_world_real_;     // where each real object is now (tracked ones move)
  bool objects_tracked_ = false;            // the object receiver placed the tracked ones this frame

  std::shared_ptr<void> emulation_;  // test only; declared first of the devices, so it goes last
  DeviceWatch camera_watch_{"Camera", 0}, tracker_watch_{"Tracker", 0}, buttons_watch_{"Buttons", 0};
  std::unique_ptr<camera::FrameSource> camera_;
  TimeNs last_frame_ns_ = 0;
  std::optional<camera::CapturedFrame> latest_;
  Inbox<gpio::ButtonEvent> presses_;
  std::unique_ptr<gpio::GpioButtons> buttons_;
  Inbox<PointerSample> samples_;
  std::mutex loop_mutex_;               // guards loop_ against the tracker's listener
  RealtimeLoop* loop_ = nullptr;
  std::unique_ptr<Interaction> interaction_;
  std::unique_ptr<tracker::TrackerStream> stream_;
  std::unique_ptr<DropJob> drop_;
  std::optional<SnapshotSchedule> snapshots_;
  nlohmann::json snapshots_taken_ = nlohmann::json::object();
  nlohmann::json snapshot_frames_ = nlohmann::json::object();  // which frame, captured when
  nlohmann::json drops_ = nlohmann::json::array();  // each drop's outcomes, for the summary

  std::optional<Menu> menu_;
  std::optional<FieldCalibration> field_;
  render::Occlusion occlusion_ = render::Occlusion::model;
  render::OutputMode output_ = render::OutputMode::composite;

  std::optional<OpenedDisplay> screen_;
  std::unique_ptr<render::Compositor> compositor_;
  std::vector<std::size_t> real_meshes_, virtual_meshes_;
  std::optional<CameraModel> model_;
  std::unique_ptr<MenuDrawing> drawing_;
  std::unique_ptr<render::TextOverlay> overlay_;
  std::size_t banner_font_ = 0;
  DepthMap occlusion_depth_;
  bool camera_tracked_ = false;
  TimeNs camera_ahead_ns_ = 0;  // how far its camera pose was predicted past the newest report
  Transform T_world_camera_ = Transform::Identity();

  TimeNs start_ns_ = 0, last_menu_status_ns_ = 0, last_log_ns_ = 0;
  std::uint64_t frames_ = 0, frames_at_status_ = 0, reports_at_status_ = 0, camera_frames_at_status_ = 0;
  std::uint64_t frames_at_log_ = 0;
  std::uint64_t camera_frames_ = 0;
  std::string ended_ = "signal";

  ServiceNotifier notifier_;             // systemd's NOTIFY_SOCKET, when it runs us
  std::optional<LoopWatchdog> watchdog_;  // when systemd asked for WATCHDOG=1
  bool stalled_for_test_ = false;
  bool camera_stalled_ = false;  // the open camera has given no frame for kCameraStallNs
  std::uint64_t camera_stalls_ = 0;
  std::uint64_t camera_connects_ = 0, camera_losses_ = 0;
  bool import_refusal_told_ = false;
  MenuScreenEvents menu_events_;
  std::vector<std::string> incident_lines_;  // calibration documents set aside, for the banner
  TimeNs incidents_until_ns_ = 0;
};

Status Appliance::set_up() {
  size_ = {s_.camera_width, s_.camera_height};
  const TimeNs retry = s_to_ns(s_.appliance_retry_s);
  camera_watch_ = DeviceWatch("Camera", retry);
  tracker_watch_ = DeviceWatch("Tracker", retry);
  buttons_watch_ = DeviceWatch("Buttons", retry);
  tracker_watch_.down(monotonic_ns(), "no tracker found yet");
  emit_event("device_missing", {{"device", "tracker"}, {"reason", tracker_watch_.why()}, {"frame", 0}});
  std::vector<SnapshotSpec> specs;
  for (const std::string& text : request_.snapshots) {
    auto spec = parse_snapshot(text);
    if (!spec) return tl::unexpected(spec.error());
    specs.push_back(*spec);
  }
  auto schedule = SnapshotSchedule::create(std::move(specs));
  if (!schedule) return tl::unexpected(schedule.error());
  snapshots_.emplace(std::move(*schedule));
  if (!snapshots_->empty()) {
    std::error_code ec;
    std::filesystem::create_directories(request_.snapshot_dir, ec);
    if (ec) return fail(Errc::io, fmt::format("--snapshot-dir {}: {}", request_.snapshot_dir, ec.message()));
  }
  auto emulation = start_test_emulation_if_asked(request_.emulation);
  if (!emulation) return tl::unexpected(emulation.error());
  emulation_ = std::move(*emulation);
  auto scene = render::load_named_scene(s_.world_scene, scenes_dir());
  if (!scene) return fail(scene.error().code, "world.scene: " + scene.error().message);
  scene_ = std::move(*scene);
  if (scene_.virtual_objects.empty()) return fail(Errc::invalid_argument, "world.scene has no virtual objects");
  manipulated_ = scene_.virtual_objects.size();
  for (std::size_t i = 0; i < scene_.virtual_objects.size(); ++i)
    if (s_.world_manipulate.empty() || scene_.virtual_objects[i].name == s_.world_manipulate) {
      manipulated_ = i;
      break;
    }
  if (manipulated_ == scene_.virtual_objects.size())
    return fail(Errc::not_found, fmt::format("world.manipulate: the scene has no virtual object '{}'", s_.world_manipulate));
  for (const auto& o : scene_.virtual_objects) T_world_virtual_.push_back(o.T_world_object);
  auto store = StateStore::open(s_.state_dir);
  if (!store) return fail(store.error().code, "state.dir: " + store.error().message);
  store_ = std::move(*store);
  occlusion_ = s_.render_occlusion;
  output_ = s_.render_output;
  if (auto prefs = store_->load(kPreferencesState, "appliance_preferences")) {
    // What the menu chose last time; a value that is not one we know keeps the configured one.
    const auto named = [&](const char* key) {
      const auto it = prefs->data.find(key);
      return it != prefs->data.end() && it->is_string() ? it->get<std::string>() : std::string();
    };
    if (!prefs->data.is_object()) {
      log()->warn("{}: not an object; using the configured modes", store_->path_of(kPreferencesState).string());
    } else {
      if (auto o = enum_named<render::Occlusion>(named("occlusion"))) occlusion_ = *o;
      if (auto o = enum_named<render::OutputMode>(named("output"))) output_ = *o;
      log()->info("preferences restored: occlusion {}, output {}", name_of(occlusion_), name_of(output_));
    }
  } else if (store_->exists(kPreferencesState)) {
    log()->warn("preferences not restored ({}); using the configured modes", prefs.error().message);
  }
  if (real_object(scene_, s_.world_object) == nullptr) {
    if (scene_.real.empty()) return fail(Errc::invalid_argument, "world.scene has no real objects");
    log()->warn("world.object: the scene has no real object '{}'; the registration registers its first, '{}'",
                s_.world_object, scene_.real.front().name);
    s_.world_object = scene_.real.front().name;
  }
  auto setup = field_setup(s_, scene_, s_.world_object, s_.field_board, s_.field_square_m);
  if (!setup) return tl::unexpected(setup.error());
  auto field = FieldCalibration::create(*setup);
  if (!field) return tl::unexpected(field.error());
  field_.emplace(std::move(*field));
  MenuOptions menu_options;
  menu_options.countdown_s = s_.menu_countdown_s;
  menu_options.min_camera_views = s_.menu_camera_views;
  menu_options.occlusion = occlusion_;
  menu_options.output = output_;
  auto menu = Menu::create(menu_options);
  if (!menu) return tl::unexpected(menu.error());
  menu_.emplace(std::move(*menu));

  // The tracker's reader thread: it finds the tracker when it comes and reconnects by itself.
  stream_ = std::make_unique<tracker::TrackerStream>(
      tracker::StreamOptions{}, [this](const tracker::PoseReport& report, TimeNs t, TimeNs) {
        const PointerSample p = control::pointer_sample_of(report, t);
        samples_.push(p);
        const std::lock_guard lock(loop_mutex_);
        if (loop_ != nullptr) loop_->offer(p);
      });

  auto screen = open_display(request_.display, size_, s_);
  if (!screen) return tl::unexpected(screen.error());
  screen_.emplace(std::move(*screen));
  if (auto ok = reload_calibration(); !ok) return ok;
  auto drawing = MenuDrawing::create(size_);
  if (!drawing) return tl::unexpected(drawing.error());
  drawing_ = std::move(*drawing);
  auto overlay = render::TextOverlay::create(size_);
  if (!overlay) return tl::unexpected(overlay.error());
  overlay_ = std::move(*overlay);
  auto font = overlay_->add_font({render::default_bold_font(), std::max(12.0, size_.height / 32.0)});
  if (!font) return tl::unexpected(font.error());
  banner_font_ = *font;
  return {};
}

// The calibration from the store, and everything built on it: the compositor at the
// camera's intrinsics, the registered models' depth map, the real-time loop.
Status Appliance::reload_calibration() {
  calibration_ = restore_calibration(*store_, scene_, size_, s_.camera_hfov_deg, s_.world_object);
  for (const auto& note : calibration_.notes) log()->info("calibration: {}", note);
  nlohmann::json incidents = nlohmann::json::array();
  for (const auto& incident : calibration_.incidents) incidents.push_back(incident.screen);
  emit_event("calibration_in_use", {{"sources", calibration_.sources}, {"all_stored", calibration_.all_stored},
                                    {"pointer_tip_mm", calibration_.tip_in_receiver ? nlohmann::json(1e3 * calibration_.tip_in_receiver->norm()) : nlohmann::json()},
                                    {"incidents", incidents}});
  // A document set aside is said on screen for a while: whoever is at the box should
  // know that it runs on an older calibration.
  for (const auto& incident : calibration_.incidents) {
    log()->error("calibration: {}", incident.log);
    incident_lines_.push_back(incident.screen);
    incidents_until_ns_ = monotonic_ns() + kIncidentShownNs;
  }
  registered_ = registered_scene(scene_, calibration_);
  T_world_real_.clear();
  for (const auto& o : registered_.real) T_world_real_.push_back(o.T_world_object);
  auto compositor = render::Compositor::create(calibration_.intrinsics, size_, {s_.render_near_m, s_.render_far_m});
  if (!compositor) return tl::unexpected(compositor.error());
  compositor_ = std::move(*compositor);
  real_meshes_.clear();
  virtual_meshes_.clear();
  for (const auto& o : scene_.real) real_meshes_.push_back(compositor_->add_mesh(o.mesh));
  for (const auto& o : scene_.virtual_objects) virtual_meshes_.push_back(compositor_->add_mesh(o.mesh));
  auto model = CameraModel::create(calibration_.intrinsics, size_);
  if (!model) return tl::unexpected(model.error());
  model_.emplace(*model);

  {
    const std::lock_guard lock(loop_mutex_);
    loop_ = nullptr;
  }
  interaction_.reset();
  auto depth = off_this_thread([this] { return control::scene_depth_map(registered_, std::nullopt); });
  if (!depth) return tl::unexpected(depth.error());
  collision_depth_ = std::move(*depth);
  if (calibration_.tip_in_receiver) {
    render::SceneObject object = scene_.virtual_objects[manipulated_];
    object.T_world_object = T_world_virtual_[manipulated_];
    auto interaction = start_pointer(registered_, collision_depth_, object, calibration_, s_);
    if (!interaction) {
      log()->warn("manipulation off: {}", interaction.error().message);
      emit_event("manipulation_off", {{"reason", interaction.error().message}});
    } else {
      interaction_ = std::move(*interaction);
      {
        const std::lock_guard lock(loop_mutex_);  // the tracker's listener takes it for every report
        loop_ = interaction_->loop.get();
      }
      log()->info("the pointer moves {} ({}), checked against {}", object.name, interaction_->loop->stats().scheduling,
                  interaction_->world->describe());
      const Vec3& g = interaction_->gravity_screen;
      emit_event("manipulation_on", {{"object", object.name}, {"scheduling", interaction_->loop->stats().scheduling},
                                     {"world", interaction_->world->describe()},
                                     {"points", name_of(interaction_->points->kind())},
                                     {"gravity_screen", {g.x(), g.y(), g.z()}}});
    }
  }
  return {};
}

void Appliance::watch_devices(TimeNs now) {
  if (camera_watch_.due(now)) {
    auto camera = open_camera_source(request_.camera, s_, screen_ ? screen_->display.get() : nullptr);
    if (!camera) {
      camera_watch_.down(now, camera.error().message);
      if (camera_watch_.attempts() == 1) {
        log()->warn("camera missing: {}; retrying every {} s", camera_watch_.why(), s_.appliance_retry_s);
        emit_event("device_missing", {{"device", "camera"}, {"reason", camera_watch_.why()}, {"frame", frames_}});
      }
    } else if ((*camera)->size().width != size_.width || (*camera)->size().height != size_.height) {
      camera_watch_.down(now, fmt::format("{} gives {}x{} frames, camera.width and camera.height say {}x{}",
                                          (*camera)->describe(), (*camera)->size().width, (*camera)->size().height,
                                          size_.width, size_.height));
      if (camera_watch_.attempts() == 1) log()->error("camera refused: {}", camera_watch_.why());
    } else {
      camera_ = std::move(*camera);
      camera_watch_.up(now);
      last_frame_ns_ = now;
      log()->info("camera: {} (frame {})", camera_->describe(), frames_);
      emit_event("device_connected", {{"device", "camera"}, {"source", camera_->describe()}, {"frame", frames_},
                                      {"connects", ++camera_connects_}, {"disconnects", camera_losses_}});
    }
  }
  if (buttons_watch_.due(now)) {
    auto buttons = gpio::GpioButtons::open(buttons_config(s_), [this](const gpio::ButtonEvent& e) { presses_.push(e); });
    if (!buttons) {
      buttons_watch_.down(now, buttons.error().message);
      if (buttons_watch_.attempts() == 1) {
        log()->warn("buttons missing: {}; retrying every {} s", buttons_watch_.why(), s_.appliance_retry_s);
        emit_event("device_missing", {{"device", "buttons"}, {"reason", buttons_watch_.why()}, {"frame", frames_}});
      }
    } else {
      buttons_ = std::move(*buttons);
      buttons_watch_.up(now);
      log()->info("buttons: open on {} (frame {})", s_.buttons_chip, frames_);
      emit_event("device_connected", {{"device", "buttons"}, {"chip", s_.buttons_chip}, {"frame", frames_}});
    }
  }
  // The tracker's reader thread looks for it itself; this only follows what it says.
  const tracker::StreamStats st = stream_->stats();
  if (st.connected && !tracker_watch_.present()) {
    tracker_watch_.up(now);
    log()->info("tracker: connected, {} (frame {})", st.device ? st.device->serial : std::string("?"), frames_);
    emit_event("device_connected", {{"device", "tracker"}, {"serial", st.device ? st.device->serial : std::string()},
                                    {"frame", frames_}, {"connects", st.connects}, {"disconnects", st.disconnects},
                                    {"reports", st.reports}, {"lost", st.lost}, {"rejected", st.rejected()}});
  } else if (!st.connected && tracker_watch_.present()) {
    tracker_watch_.down(now, st.disconnect_reason.empty() ? st.status : st.disconnect_reason);
    log()->warn("tracker: lost ({}) (frame {})", tracker_watch_.why(), frames_);
    emit_event("device_lost", {{"device", "tracker"}, {"reason", tracker_watch_.why()}, {"frame", frames_},
                               {"connects", st.connects}, {"disconnects", st.disconnects}, {"reports", st.reports},
                               {"lost", st.lost}, {"rejected", st.rejected()}});
  } else if (!st.connected && !st.status.empty() && st.status != tracker_watch_.why()) {
    tracker_watch_.down(now, st.status);
    emit_event("device_missing", {{"device", "tracker"}, {"reason", tracker_watch_.why()}, {"frame", frames_}});
  }
}

void Appliance::next_frame(TimeNs now) {
  if (!camera_) {
    // No camera: the screen still runs, at the display's rate, to say what is missing.
    std::this_thread::sleep_for(std::chrono::duration<double>(1.0 / s_.display_fps));
    return;
  }
  auto frame = camera_->next(kFrameWaitNs);
  if (frame) {
    latest_ = std::move(*frame);
    const TimeNs arrived = monotonic_ns();
    if (camera_stalled_) {
      camera_stalled_ = false;
      log()->info("camera: frames again after {:.1f} s without (frame {})", 1e-9 * static_cast<double>(arrived - last_frame_ns_), frames_);
      emit_event("camera_frames_again", {{"frame", frames_}, {"after_s", 1e-9 * static_cast<double>(arrived - last_frame_ns_)}});
    }
    last_frame_ns_ = arrived;
    ++camera_frames_;
    snapshots_->on_first_frame(last_frame_ns_);
    field_->on_camera_frame(latest_->image, *menu_);
    return;
  }
  const bool timed_out = frame.error().code == Errc::timeout;
  if (timed_out && !camera_stalled_ && now - last_frame_ns_ > kCameraStallNs) {
    camera_stalled_ = true;
    ++camera_stalls_;
    log()->warn("camera stalled: no frame for {:.1f} s (frame {})", 1e-9 * static_cast<double>(now - last_frame_ns_), frames_);
    emit_event("camera_stalled", {{"frame", frames_}, {"without_s", 1e-9 * static_cast<double>(now - last_frame_ns_)},
                                  {"stalls", camera_stalls_}});
  }
  const bool lost = timed_out && now - last_frame_ns_ > kCameraLostNs;
  if (!timed_out || lost) {
    const std::string why = lost ? fmt::format("no frame for {} s", kCameraLostNs / 1'000'000'000) : frame.error().message;
    camera_stalled_ = false;
    log()->warn("camera lost: {} (frame {})", why, frames_);
    emit_event("device_lost", {{"device", "camera"}, {"reason", why}, {"frame", frames_},
                               {"connects", camera_connects_}, {"disconnects", ++camera_losses_}});
    latest_.reset();
    camera_.reset();
    if (compositor_) compositor_->forget_dmabufs();  // let the lost camera's buffers go
    camera_watch_.down(now, why);
  }
}

void Appliance::save_preferences() {
  const StateDocument doc{"appliance_preferences", 1, 0,
                          {{"occlusion", std::string(name_of(occlusion_))}, {"output", std::string(name_of(output_))}}};
  if (auto ok = store_->save(kPreferencesState, doc); !ok) {
    log()->error("preferences not saved: {}", ok.error().message);
    menu_->on_notice("Not saved: " + ok.error().message);
  }
}

void Appliance::carry_out(std::vector<MenuCommand> commands) {
  bool reload = false;
  for (const MenuCommand& c : commands) {
    log()->info("menu: {}", to_string(c));
    emit_event("menu_command", {{"command", to_string(c)}});
    if (std::holds_alternative<menu::Accept>(c) || std::holds_alternative<menu::RestoreLastGood>(c) ||
        std::holds_alternative<menu::FactoryReset>(c))
      reload = true;
    if (const auto* o = std::get_if<menu::SetOcclusion>(&c)) {
      occlusion_ = o->mode;
      save_preferences();
    } else if (const auto* out = std::get_if<menu::SetOutput>(&c)) {
      output_ = out->mode;
      save_preferences();
    } else if (std::holds_alternative<menu::DropObjects>(c)) {
      collect_drop(monotonic_ns());
      if (drop_) {
        menu_->on_notice("Already dropping");
        continue;
      }
      DropRequest request = drop_request(registered_, s_);
      request.gravity.max_steps = 5000;
      std::vector<std::size_t> objects;
      std::vector<Transform> starts;
      for (std::size_t i = 0; i < scene_.virtual_objects.size(); ++i) {
        if (i == manipulated_ && interaction_) continue;  // the real-time loop's own
        objects.push_back(i);
        starts.push_back(T_world_virtual_[i]);
      }
      // The world as it is now: a tracked real object has taken its model along, so its
      // depth map is rendered afresh (on the drop's thread).
      render::Scene world = registered_;
      bool moved = false;
      for (std::size_t i = 0; i < world.real.size(); ++i) {
        moved = moved || (world.real[i].T_rcv_object && !world.real[i].T_world_object.isApprox(T_world_real_[i]));
        world.real[i].T_world_object = T_world_real_[i];
      }
      if (moved) world.depth_map.reset();  // a depth-map file shows the world as it was
      drop_ = std::make_unique<DropJob>(std::move(world), moved ? std::nullopt : std::optional<DepthMap>(collision_depth_),
                                        request, objects, starts);
      menu_->on_notice("Dropping...");
    }
  }
  field_->carry_out(commands, *menu_);
  if (reload) {
    if (auto ok = reload_calibration(); !ok) {
      log()->error("calibration not reloaded: {}", ok.error().message);
      menu_->on_notice("Not in use yet: " + ok.error().message);
    }
  }
}

void Appliance::update_status(TimeNs now) {
  if (now - last_menu_status_ns_ < 1'000'000'000) return;
  const double dt = 1e-9 * static_cast<double>(now - last_menu_status_ns_);
  const auto st = stream_->stats();
  MenuStatus status;
  status.tracker_hz = static_cast<double>(st.reports - reports_at_status_) / dt;
  status.tracker_drops = st.lost;
  status.camera_fps = static_cast<double>(camera_frames_ - camera_frames_at_status_) / dt;
  status.render_fps = static_cast<double>(frames_ - frames_at_status_) / dt;
  if (interaction_) {
    const auto j = interaction_->loop->stats().jitter;
    status.loop_jitter_p99_us = j.p99_us;
    status.loop_jitter_max_us = j.max_us;
  }
  field_->fill_ages(status);
  menu_->on_status(status);
  reports_at_status_ = st.reports;
  camera_frames_at_status_ = camera_frames_;
  frames_at_status_ = frames_;
  last_menu_status_ns_ = now;
}

// Once a frame: WATCHDOG=1 at half systemd's interval while the real-time loop ticks.
// A render loop that hangs never gets here, so either loop hanging starves the watchdog
// and systemd restarts the service (Restart=on-failure).
void Appliance::feed_watchdog(TimeNs now) {
  if (kTestHooks && request_.stall_realtime_at_s > 0 && !stalled_for_test_ && interaction_ &&
      now - start_ns_ > s_to_ns(request_.stall_realtime_at_s)) {
    log()->warn("test: the real-time loop is made to hang now (--test-stall-realtime-at)");
    interaction_->loop->stall_for_test();
    stalled_for_test_ = true;
  }
  if (!watchdog_) return;
  const std::optional<std::uint64_t> ticks =
      interaction_ ? std::optional<std::uint64_t>(interaction_->loop->ticks()) : std::nullopt;
  switch (watchdog_->check(now, ticks)) {
    case LoopWatchdog::Decision::not_due: return;
    case LoopWatchdog::Decision::feed:
      if (auto sent = notifier_.send("WATCHDOG=1"); !sent) log()->warn("watchdog: {}", sent.error().message);
      return;
    case LoopWatchdog::Decision::withhold:
      log()->error("watchdog: not fed: the real-time loop has not ticked since the last check ({} ticks)", *ticks);
      emit_event("watchdog_withheld", {{"loop_ticks", *ticks}});
      (void)notifier_.send("STATUS=watchdog not fed: the real-time loop has stopped ticking");
      return;
  }
}

void Appliance::log_status(TimeNs now) {
  if (now - last_log_ns_ < s_to_ns(s_.appliance_status_interval_s)) return;
  const double dt = 1e-9 * static_cast<double>(now - last_log_ns_);
  const auto st = stream_->stats();
  std::string missing;
  nlohmann::json missing_devices = nlohmann::json::array();
  for (const DeviceWatch* w : {&camera_watch_, &tracker_watch_, &buttons_watch_}) {
    if (w->present()) continue;
    missing += (missing.empty() ? "" : ", ") + w->name();
    missing_devices.push_back(w->name());
  }
  std::string loop = "off";
  if (interaction_) {
    const LoopStats ls = interaction_->loop->stats();
    loop = fmt::format("{} ticks, jitter p99 {:.0f} us, max {:.0f} us", ls.ticks, ls.jitter.p99_us, ls.jitter.max_us);
  }
  log()->info("status: render {:.1f} fps; camera {}; tracker {} ({} reports, {} lost, {} rejected); buttons {}; "
              "loop {}; camera pose {}; occlusion {}, output {}; missing: {}",
              static_cast<double>(frames_ - frames_at_log_) / dt,
              camera_ ? (camera_stalled_ ? std::string("stalled") : camera_->status().state) : std::string("missing"),
              st.connected ? "connected" : "missing", st.reports, st.lost, st.rejected(), buttons_ ? "open" : "missing", loop,
              camera_tracked_ ? "tracked" : "the scene's", name_of(occlusion_), name_of(output_),
              missing.empty() ? "nothing" : missing);
  emit_event("status", {{"interval_s", dt}, {"render_fps", static_cast<double>(frames_ - frames_at_log_) / dt},
                        {"camera", camera_ ? (camera_stalled_ ? std::string("stalled") : camera_->status().state) : std::string("missing")},
                        {"tracker", st.connected ? "connected" : "missing"},
                        {"tracker_reports", st.reports}, {"tracker_lost", st.lost}, {"tracker_rejected", st.rejected()},
                        {"buttons", buttons_ ? "open" : "missing"},
                        {"loop_ticks", interaction_ ? nlohmann::json(interaction_->loop->stats().ticks) : nlohmann::json()},
                        {"camera_pose", camera_tracked_ ? "tracked" : "scene"},
                        {"occlusion", name_of(occlusion_)}, {"output", name_of(output_)},
                        {"camera_frames", compositor_ ? video_path_json(compositor_->video_path()) : nullptr},
                        {"missing", missing_devices}, {"frame", frames_}});
  if (auto sent = notifier_.send(fmt::format("STATUS=render {:.1f} fps; missing: {}{}",
                                            static_cast<double>(frames_ - frames_at_log_) / dt,
                                            missing.empty() ? "nothing" : missing,
                                            watchdog_ && watchdog_->withholding() ? "; watchdog not fed: the real-time loop has stopped ticking" : ""));
      !sent)
    log()->warn("service status: {}", sent.error().message);
  frames_at_log_ = frames_;
  last_log_ns_ = now;
}

// A receiver's pose at the camera frame's capture time, while the tracker is there;
// `ahead_ns`: how far past the newest report it was predicted (0: interpolated).
std::optional<Transform> Appliance::receiver_at_frame(tracker::Receiver receiver, TimeNs* ahead_ns) const {
  if (ahead_ns) *ahead_ns = 0;
  if (!latest_ || !tracker_watch_.present()) return std::nullopt;
  const tracker::PoseHistory& history = stream_->history(receiver);
  if (auto T = history.pose_at(latest_->t_ns)) return T;
  // A frame newer than the newest report (the reports are late, the frame came first):
  // predicted at constant velocity from the last reports, up to kPredictNs ahead. A
  // held report lags the motion (a 28 ms hold while walking put the occlusion 100
  // pixels off in hil_scenario_moving_camera), and a jump to the scene's pose would be
  // far worse. A longer gap or a lost fix is not bridged: the scene's pose is used, and
  // said so.
  constexpr TimeNs kPredictNs = 200'000'000;
  TimeNs newest_ns = 0;
  auto T = history.predict(latest_->t_ns, kPredictNs, 10'000'000, &newest_ns);
  if (T && ahead_ns) *ahead_ns = latest_->t_ns - newest_ns;
  return T;
}

Status Appliance::draw(TimeNs now) {
  // Where the camera is: its receiver's pose at the frame's time, through the mount.
  T_world_camera_ = scene_.T_world_camera;
  camera_tracked_ = false;
  camera_ahead_ns_ = 0;
  if (calibration_.T_rcv_camera) {
    if (auto T = receiver_at_frame(tracker::Receiver::camera, &camera_ahead_ns_)) {
      T_world_camera_ = calibration_.T_world_tracker * *T * *calibration_.T_rcv_camera;
      camera_tracked_ = true;
    }
  }
  // A real object carrying the object receiver takes its registered model along: the
  // occlusion (model or depth map, rendered below from these poses) and the next drop's
  // collision world follow it. Without a report it stays at its last pose.
  const std::optional<Transform> object_receiver = receiver_at_frame(tracker::Receiver::object);
  objects_tracked_ = object_receiver.has_value();
  if (object_receiver)
    for (std::size_t i = 0; i < registered_.real.size(); ++i)
      if (const auto& mount = registered_.real[i].T_rcv_object)
        T_world_real_[i] = render::tracked_pose(calibration_.T_world_tracker, *object_receiver, *mount);
  const Transform T_camera_world = T_world_camera_.inverse();
  if (interaction_) {
    ObjectPose pose;
    if (interaction_->loop->latest(pose)) {
      T_world_virtual_[manipulated_] = pose.T_world_object.transform();
      if (pose.held && pose.blocked) snapshots_->on_blocked(now);
    }
  }
  collect_drop(now);

  const MenuView view = menu_->view();
  if (view.screen == Screen::verdict) snapshots_->on_verdict(now);
  menu_events_.on_view(view, frames_);
  render::Frame f;
  f.occlusion = occlusion_;
  f.mode = output_;
  f.edges = s_.render_edges;
  f.depth_bias_per_m = s_.render_depth_bias_per_m;
  f.soft.ramp_fraction = s_.render_soft_ramp;
  if (latest_) f.video = latest_->image;
  for (std::size_t i = 0; i < registered_.real.size(); ++i) {
    const auto& o = registered_.real[i];
    f.real.push_back({real_meshes_[i], T_camera_world * T_world_real_[i], o.colour, false, o.material});
  }
  for (std::size_t i = 0; i < scene_.virtual_objects.size(); ++i) {
    const auto& o = scene_.virtual_objects[i];
    f.virtual_objects.push_back({virtual_meshes_[i], T_camera_world * T_world_virtual_[i], o.colour,
                                 s_.render_show_bounds, o.material});
  }
  f.wireframe_real = s_.render_wireframe_real || snapshots_->wireframe_due(now);
  if (view.overlay == Overlay::wireframe) {
    // The registration's verdict: the proposed pose of the object as lines over the video.
    if (auto proposed = field_->proposed_object()) {
      if (const auto* object = real_object(scene_, s_.world_object)) {
        const std::size_t k = static_cast<std::size_t>(object - scene_.real.data());
        f.real = {{real_meshes_[k], T_camera_world * *proposed, object->colour, false, object->material}};
        f.wireframe_real = true;
        f.occlusion = render::Occlusion::model;
      }
    }
  }
  if (f.occlusion == render::Occlusion::depth) {
    // The paper's depth map of the registered models, re-rendered from this frame's pose:
    // one seen from elsewhere would hide the wrong pixels once the camera moves.
    auto depth = render::artificial_depth_map(*compositor_, f.real);
    if (!depth) return tl::unexpected(depth.error());
    occlusion_depth_ = std::move(*depth);
    f.depth = &occlusion_depth_;
  }
  if (auto ok = compositor_->render(f); !ok) return ok;
  if (const render::VideoPathStats& vp = compositor_->video_path(); vp.refused > 0 && !import_refusal_told_) {
    import_refusal_told_ = true;  // once: each refused buffer is uploaded from then on
    log()->warn("camera frames are copied to the GPU: {}", vp.refusal);
    emit_event("camera_frames_copied", {{"reason", vp.refusal}, {"frame", frames_}});
  }

  const double half = std::max(3.0, size_.height / 240.0);
  for (const Vec2& corner : field_->target_corners())
    overlay_->fill({corner.x() - half, corner.y() - half, 2 * half, 2 * half}, {0.1f, 1.0f, 0.2f, 0.9f});
  if (view.overlay == Overlay::landmark && view.landmark >= 0 &&
      view.landmark < static_cast<int>(scene_.landmarks.size())) {
    const Vec3 p = T_camera_world * scene_.landmarks[static_cast<std::size_t>(view.landmark)].p_world;
    if (auto px = model_->project(p)) {
      const double ring = size_.height / 40.0, t = std::max(2.0, size_.height / 360.0);
      const render::Colour amber{1.0f, 0.75f, 0.1f, 1.0f};
      overlay_->fill({px->x() - ring, px->y() - ring, 2 * ring, t}, amber);
      overlay_->fill({px->x() - ring, px->y() + ring - t, 2 * ring, t}, amber);
      overlay_->fill({px->x() - ring, px->y() - ring, t, 2 * ring}, amber);
      overlay_->fill({px->x() + ring - t, px->y() - ring, t, 2 * ring}, amber);
    }
  }
  // What is missing, in a red band along the top, over everything but the menu.
  const DeviceWatch* watches[] = {&camera_watch_, &tracker_watch_, &buttons_watch_};
  auto lines = missing_lines(watches);
  if (camera_stalled_) {
    lines.insert(lines.begin(), fmt::format("Camera stalled: no frame for {:.1f} s", 1e-9 * static_cast<double>(now - last_frame_ns_)));
  }
  if (now < incidents_until_ns_) {
    lines.insert(lines.end(), incident_lines_.begin(), incident_lines_.end());
  } else {
    incident_lines_.clear();
  }
  if (!lines.empty()) {
    const render::FontMetrics& m = overlay_->metrics(banner_font_);
    const double pad = m.cap_height * 0.6, width = size_.width - 2 * pad;
    std::vector<std::string> wrapped;
    for (const auto& line : lines)
      for (auto& w : overlay_->wrap(banner_font_, line, width - 2 * pad)) wrapped.push_back(std::move(w));
    overlay_->fill({pad, pad, width, 2 * pad + static_cast<double>(wrapped.size()) * m.line_height}, {0.55f, 0.0f, 0.0f, 0.92f});
    for (std::size_t i = 0; i < wrapped.size(); ++i)
      overlay_->text(banner_font_, 2 * pad, pad * 1.5 + m.ascent + static_cast<double>(i) * m.line_height, wrapped[i], {1, 1, 1, 1});
  }
  if (auto ok = overlay_->draw(compositor_->framebuffer()); !ok) return ok;
  if (auto ok = drawing_->draw(view, compositor_->framebuffer()); !ok) return ok;
  take_snapshots(now);
  if (auto ok = screen_->display->present(compositor_->framebuffer(), size_); !ok) return ok;
  // What this frame showed and when its inputs were measured: the camera frame's capture
  // time, and the camera pose's (the capture time, less how far it was predicted). Built
  // only when a stream is open: this runs every frame.
  if (events_open())
    emit_event("frame_presented",
               {{"frame", frames_},
                {"capture_ns", latest_ ? nlohmann::json(latest_->t_ns) : nlohmann::json()},
                {"camera_pose", camera_tracked_ ? "tracked" : "scene"},
                {"pose_ns", latest_ && camera_tracked_ ? nlohmann::json(latest_->t_ns - camera_ahead_ns_) : nlohmann::json()},
                {"menu", to_string(view.screen)},
                {"banner", lines}});
  return {};
}

// A finished drop: its objects where they came to rest.
void Appliance::collect_drop(TimeNs now) {
  if (!drop_ || !drop_->done()) return;
  for (const auto& [i, T] : drop_->rests()) T_world_virtual_[i] = T;
  for (const auto& line : drop_->lines()) log()->info("drop: {}", line);
  drops_.push_back(drop_->results());
  emit_event("drop_at_rest", {{"results", drops_.back()}, {"frame", frames_}});
  menu_->on_notice("Objects at rest");
  drop_.reset();
  snapshots_->on_rest(now);
}

void Appliance::take_snapshots(TimeNs now) {
  for (const SnapshotSpec& spec : snapshots_->due(now)) {
    const auto rgba = compositor_->read_rgba();
    cv::Mat image(size_.height, size_.width, CV_8UC4, const_cast<std::uint8_t*>(rgba.data())), bgra;
    cv::cvtColor(image, bgra, cv::COLOR_RGBA2BGRA);
    const std::string path = (std::filesystem::path(request_.snapshot_dir) / (spec.name + ".png")).string();
    if (!cv::imwrite(path, bgra)) {
      log()->error("snapshot {}: cannot write {}", spec.name, path);
      continue;
    }
    snapshots_taken_[spec.name] = path;
    // The camera frame's capture time (CLOCK_MONOTONIC): a test replays the scene to it.
    snapshot_frames_[spec.name] = {{"frame", frames_},
                                   {"capture_ns", latest_ ? latest_->t_ns : TimeNs{0}},
                                   {"camera_pose", camera_tracked_ ? "tracked" : "scene"},
                                   {"camera_pose_predicted_ms", 1e-6 * static_cast<double>(camera_ahead_ns_)}};
    // Where the appliance put each tracked real object in this frame.
    for (std::size_t i = 0; i < registered_.real.size(); ++i)
      if (registered_.real[i].T_rcv_object)
        snapshot_frames_[spec.name]["tracked_objects"][registered_.real[i].name] = {
            {"pose_in_world", transform_json(T_world_real_[i])}, {"pose", objects_tracked_ ? "tracked" : "registered"}};
    log()->info("snapshot {}: {} (frame {})", spec.name, path, frames_);
    emit_event("snapshot", {{"name", spec.name}, {"path", path}, {"frame", frames_}});
  }
}

int Appliance::run() {
  stop_requested = false;
  std::signal(SIGTERM, on_run_stop_signal);
  std::signal(SIGINT, on_run_stop_signal);
  struct RestoreSignals {
    ~RestoreSignals() {
      std::signal(SIGTERM, SIG_DFL);
      std::signal(SIGINT, SIG_DFL);
    }
  } restore_signals;
  // A broken notify socket must not keep the kiosk dark: without it systemd may time the
  // start out, but outside systemd (or with a stale NOTIFY_SOCKET) the screen still runs.
  if (auto notifier = ServiceNotifier::from_environment(); notifier) {
    notifier_ = std::move(*notifier);
  } else {
    log()->warn("service notification off: {}", notifier.error().message);
  }
  if (auto ok = set_up(); !ok) return failed(ok.error());
  if (const auto interval = notifier_.watchdog_interval()) {
    watchdog_.emplace(*interval);
    log()->info("watchdog: fed every {:.1f} s while the render and real-time loops run", 0.5e-9 * static_cast<double>(*interval));
    emit_event("watchdog_on", {{"feed_every_s", 0.5e-9 * static_cast<double>(*interval)}});
  }
  if (auto sent = notifier_.send("READY=1\nSTATUS=running"); !sent)
    log()->warn("service notification: {}", sent.error().message);
  log()->info("running on {}; world {}; occlusion {}, output {}; state in {}", screen_->display->describe(),
              s_.world_scene, name_of(occlusion_), name_of(output_), s_.state_dir);
  emit_event("started", {{"command", "run"}, {"display", screen_->display->describe()}, {"world", s_.world_scene},
                         {"occlusion", name_of(occlusion_)}, {"output", name_of(output_)}, {"state_dir", s_.state_dir}});
  start_ns_ = last_menu_status_ns_ = last_log_ns_ = monotonic_ns();
  while (!stop_requested && !screen_->display->close_requested()) {
    const TimeNs now = monotonic_ns();
    if (request_.max_s > 0 && now - start_ns_ > s_to_ns(request_.max_s)) {
      ended_ = "--max-s";
      break;
    }
    if (request_.exit_after_snapshots && snapshots_->all_taken()) {
      ended_ = "snapshots taken";
      break;
    }
    watch_devices(now);
    next_frame(now);
    for (const gpio::ButtonEvent& e : presses_.take()) {
      emit_event("button", {{"button", gpio::to_string(e.button)}, {"action", gpio::to_string(e.action)},
                            {"at_ns", e.t_ns}});
      menu_->on_button(e);
    }
    menu_->on_tick(monotonic_ns());
    for (const PointerSample& p : samples_.take()) field_->on_pointer(p, *menu_);
    for (auto commands = menu_->take_commands(); !commands.empty(); commands = menu_->take_commands())
      carry_out(std::move(commands));
    update_status(now);
    log_status(now);
    if (auto ok = draw(now); !ok) return failed(ok.error());
    feed_watchdog(now);
    ++frames_;
  }
  (void)notifier_.send("STOPPING=1");  // systemd stops waiting for the watchdog
  if (screen_->display->close_requested()) ended_ = "window closed";
  const TimeNs stopping = monotonic_ns();
  drop_.reset();
  {
    const std::lock_guard lock(loop_mutex_);
    loop_ = nullptr;
  }
  stream_->stop();
  if (buttons_) buttons_->stop();
  const bool manipulating = interaction_ != nullptr;
  interaction_.reset();
  const auto st = stream_->stats();
  // Where every virtual object is at the end, for scenarios that check it against the truth.
  nlohmann::json objects = nlohmann::json::object();
  for (std::size_t i = 0; i < scene_.virtual_objects.size(); ++i)
    objects[scene_.virtual_objects[i].name] = {{"pose_in_world", transform_json(T_world_virtual_[i])},
                                               {"pointer", i == manipulated_ && manipulating}};
  nlohmann::json summary = {{"frames", frames_},
                            {"seconds", 1e-9 * static_cast<double>(monotonic_ns() - start_ns_)},
                            {"ended", ended_},
                            {"stop_ms", 1e-6 * static_cast<double>(monotonic_ns() - stopping)},
                            {"tracker_reports", st.reports},
                            {"tracker_connects", st.connects},
                            {"tracker_disconnects", st.disconnects},
                            {"tracker_rejected", st.rejected()},
                            {"tracker_lost", st.lost},
                            {"camera_frames", camera_frames_},
                            {"camera_stalls", camera_stalls_},
                            {"button_events", buttons_ ? buttons_->stats().events : 0},
                            {"buttons_library", buttons_ ? nlohmann::json(gpio::library_version()) : nullptr},
                            {"snapshots", snapshots_taken_},
                            {"snapshot_frames", snapshot_frames_},
                            {"drops", drops_},
                            {"objects", objects},
                            {"state_dir", s_.state_dir}};
  emit_event("stopped", {{"command", "run"}, {"summary", summary}});
  std::cout << summary.dump(2) << "\n";
  return 0;
}

}  // namespace

void add_run_command(CLI::App& app, const std::function<void(CLI::App*, Action)>& set_action) {
  auto r = std::make_shared<RunRequest>();
  auto* c = app.add_subcommand("run", "run the kiosk on the configured devices (the appliance)");
  c->add_option("--camera", r->camera, "the camera source: libcamera[:ID], file:PATH, shm:NAME or emulated "
                                       "(default: camera.source)");
  c->add_option("--max-s", r->max_s, "stop after this many seconds (0: on SIGTERM or SIGINT)")->check(CLI::Range(0.0, 1e7));
  add_display_options(*c, r->display);
  c->add_option("--snapshot", r->snapshots,
                "keep a frame as SNAPSHOT_DIR/NAME.png: NAME=SECONDS (after the first camera frame), NAME=rest[+S] "
                "(after a drop came to rest), NAME=blocked[+S] (after the pointer's object was stopped), "
                "NAME=verdict[+S] (after a field calibration's verdict was shown); ',wireframe' draws the real "
                "models' wireframe in it. Repeatable");
  c->add_option("--snapshot-dir", r->snapshot_dir, "where the snapshots go")->capture_default_str();
  c->add_flag("--exit-after-snapshots", r->exit_after_snapshots, "stop once every snapshot is taken");
  if constexpr (kTestHooks) {
    c->add_option("--test-stall-realtime-at", r->stall_realtime_at_s,
                  "TEST ONLY: make the real-time loop hang this many seconds after the start (the service "
                  "watchdog's test)")
        ->check(CLI::Range(0.0, 1e7))
        ->group("Test only");
  }
  add_test_emulation_options(*c, r->emulation);
  set_action(c, [r](const Settings& s) { return Appliance(*r, s).run(); });
}

}  // namespace arkiosk::app
