// The appliance's loop, its start and its summary (appliance.hpp has the plan).
#include "appliance.hpp"

#include <atomic>
#include <csignal>
#include <filesystem>
#include <iostream>

#include <fmt/format.h>

#include "arkiosk/core/event_log.hpp"
#include "arkiosk/core/log.hpp"
#include "arkiosk/core/transform_json.hpp"

namespace arkiosk::runtime {
namespace {

auto log() { return logger("run"); }

constexpr std::string_view kPreferencesState = "preferences";

std::atomic<bool> stop_requested{false};
extern "C" void on_run_stop_signal(int) { stop_requested = true; }

// A signal stops the loop and lets everything close in order; the default handlers
// come back on the way out.
struct StopOnSignals {
  StopOnSignals() {
    stop_requested = false;
    std::signal(SIGTERM, on_run_stop_signal);
    std::signal(SIGINT, on_run_stop_signal);
  }
  ~StopOnSignals() {
    std::signal(SIGTERM, SIG_DFL);
    std::signal(SIGINT, SIG_DFL);
  }
  StopOnSignals(const StopOnSignals&) = delete;
  StopOnSignals& operator=(const StopOnSignals&) = delete;
};

std::string_view command_name(Purpose p) { return p == Purpose::run ? "run" : "calibrate field"; }

}  // namespace

Status Appliance::set_up() {
  size_ = {s_.camera_width, s_.camera_height};
  const TimeNs retry = s_to_ns(s_.appliance_retry_s);
  dev_.camera_watch = DeviceWatch("Camera", retry);
  dev_.tracker_watch = DeviceWatch("Tracker", retry);
  dev_.buttons_watch = DeviceWatch("Buttons", retry);
  dev_.tracker_watch.down(monotonic_ns(), "no tracker found yet");
  emit_event("device_missing", {{"device", "tracker"}, {"reason", dev_.tracker_watch.why()}, {"frame", 0}});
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
  if (auto ok = load_world(); !ok) return ok;
  if (auto ok = create_menu(); !ok) return ok;
  // The tracker's reader thread: each report to the field flows and the real-time loop.
  dev_.tracker = open_tracker([this](const tracker::PoseReport& report, TimeNs t, TimeNs) {
    const control::PointerSample p = control::pointer_sample_of(report, t);
    dev_.samples.push(p);
    const std::lock_guard lock(world_.loop_mutex);
    if (world_.loop != nullptr) world_.loop->offer(p);
  });
  if (auto ok = open_devices_at_start(); !ok) return ok;
  auto screen = open_display(request_.display, size_, s_);
  if (!screen) return tl::unexpected(screen.error());
  frame_.screen.emplace(std::move(*screen));
  if (auto ok = reload_calibration(); !ok) return ok;
  return create_frame_resources();
}

// The scene, the object the pointer moves, the state store and the menu's last modes.
Status Appliance::load_world() {
  auto scene = render::load_named_scene(s_.world_scene, scenes_dir());
  if (!scene) return fail(scene.error().code, (running_the_kiosk() ? "world.scene: " : "") + scene.error().message);
  world_.scene = std::move(*scene);
  const auto& virtuals = world_.scene.virtual_objects;
  if (running_the_kiosk()) {
    if (virtuals.empty()) return fail(Errc::invalid_argument, "world.scene has no virtual objects");
    world_.manipulated = virtuals.size();
    for (std::size_t i = 0; i < virtuals.size() && world_.manipulated == virtuals.size(); ++i)
      if (s_.world_manipulate.empty() || virtuals[i].name == s_.world_manipulate) world_.manipulated = i;
    if (world_.manipulated == virtuals.size())
      return fail(Errc::not_found, fmt::format("world.manipulate: the scene has no virtual object '{}'", s_.world_manipulate));
  }
  for (const auto& o : virtuals) world_.T_world_virtual.push_back(o.T_world_object);
  auto store = StateStore::open(s_.state_dir);
  if (!store) return fail(store.error().code, (running_the_kiosk() ? "state.dir: " : "") + store.error().message);
  store_ = std::move(*store);
  occlusion_ = s_.render_occlusion;
  output_ = s_.render_output;
  if (running_the_kiosk()) restore_preferences();
  if (running_the_kiosk() && real_object(world_.scene, s_.world_object) == nullptr) {
    if (world_.scene.real.empty()) return fail(Errc::invalid_argument, "world.scene has no real objects");
    log()->warn("world.object: the scene has no real object '{}'; the registration registers its first, '{}'",
                s_.world_object, world_.scene.real.front().name);
    s_.world_object = world_.scene.real.front().name;
  }
  return {};
}

// What the menu chose last time; a value that is not one we know keeps the configured one.
void Appliance::restore_preferences() {
  auto prefs = store_->load(kPreferencesState, "appliance_preferences");
  if (!prefs) {
    if (store_->exists(kPreferencesState))
      log()->warn("preferences not restored ({}); using the configured modes", prefs.error().message);
    return;
  }
  if (!prefs->data.is_object()) {
    log()->warn("{}: not an object; using the configured modes", store_->path_of(kPreferencesState).string());
    return;
  }
  const auto named = [&](const char* key) {
    const auto it = prefs->data.find(key);
    return it != prefs->data.end() && it->is_string() ? it->get<std::string>() : std::string();
  };
  if (auto o = enum_named<render::Occlusion>(named("occlusion"))) occlusion_ = *o;
  if (auto o = enum_named<render::OutputMode>(named("output"))) output_ = *o;
  log()->info("preferences restored: occlusion {}, output {}", name_of(occlusion_), name_of(output_));
}

void Appliance::save_preferences() {
  const StateDocument doc{"appliance_preferences", 1, 0,
                          {{"occlusion", std::string(name_of(occlusion_))}, {"output", std::string(name_of(output_))}}};
  if (auto ok = store_->save(kPreferencesState, doc); !ok) {
    log()->error("preferences not saved: {}", ok.error().message);
    menu_->on_notice("Not saved: " + ok.error().message);
  }
}

Status Appliance::create_menu() {
  auto setup = field_setup(s_, world_.scene);
  if (!setup) return tl::unexpected(setup.error());
  auto field = field::FieldCalibration::create(*setup);
  if (!field) return tl::unexpected(field.error());
  field_.emplace(std::move(*field));
  field::MenuOptions options;
  options.countdown_s = s_.menu_countdown_s;
  options.min_camera_views = s_.menu_camera_views;
  if (running_the_kiosk()) {
    options.occlusion = occlusion_;
    options.output = output_;
  }
  auto menu = field::Menu::create(options);
  if (!menu) return tl::unexpected(menu.error());
  menu_.emplace(std::move(*menu));
  return {};
}

// One turn of the loop: devices, input, the menu's commands, the figures.
Status Appliance::turn(TimeNs now) {
  watch_devices(now);
  if (auto ok = next_frame(now); !ok) return ok;
  for (const gpio::ButtonEvent& e : dev_.presses.take()) {
    emit_event("button", {{"button", gpio::to_string(e.button)}, {"action", gpio::to_string(e.action)},
                          {"at_ns", e.t_ns}});
    menu_->on_button(e);
  }
  menu_->on_tick(monotonic_ns());
  for (const control::PointerSample& p : dev_.samples.take()) field_->on_pointer(p, *menu_);
  for (auto commands = menu_->take_commands(); !commands.empty(); commands = menu_->take_commands())
    carry_out(std::move(commands));
  update_status(now);
  log_status(now);
  return {};
}

int Appliance::run() {
  const StopOnSignals stop_on_signals;
  const auto failed = [](const Error& e) {
    log()->error("{}", e.message);
    return 1;
  };
  start_service();
  if (auto ok = set_up(); !ok) return failed(ok.error());
  service_ready();
  const std::string display = frame_.screen->display->describe();
  if (running_the_kiosk()) {
    log()->info("running on {}; world {}; occlusion {}, output {}; state in {}", display, s_.world_scene,
                name_of(occlusion_), name_of(output_), s_.state_dir);
  } else {
    log()->info("field calibration on {} with {}; press OK for the menu", display, dev_.camera->describe());
  }
  emit_event("started", {{"command", command_name(request_.purpose)}, {"display", display},
                         {"camera", dev_.camera ? nlohmann::json(dev_.camera->describe()) : nlohmann::json()},
                         {"world", s_.world_scene}, {"occlusion", name_of(occlusion_)},
                         {"output", name_of(output_)}, {"state_dir", s_.state_dir}});
  start_ns_ = service_.last_menu_status_ns = service_.last_log_ns = monotonic_ns();
  while (!stop_requested && !frame_.screen->display->close_requested()) {
    const TimeNs now = monotonic_ns();
    if (request_.max_s > 0 && now - start_ns_ > s_to_ns(request_.max_s)) {
      if (!running_the_kiosk()) log()->warn("--max-s {} reached", request_.max_s);
      ended_ = running_the_kiosk() ? "--max-s" : "time or window";
      break;
    }
    if (request_.exit_after_snapshots && snapshots_->all_taken()) {
      ended_ = "snapshots taken";
      break;
    }
    if (auto ok = turn(now); !ok) return failed(ok.error());
    if (auto ok = draw(now); !ok) return failed(ok.error());
    feed_watchdog(now);
    ++frames_;
    if (menu_closed_) {  // the field menu closed: its closed screen was drawn
      ended_ = "menu closed";
      break;
    }
  }
  (void)service_.notifier.send("STOPPING=1");  // systemd stops waiting for the watchdog
  if (frame_.screen->display->close_requested()) ended_ = running_the_kiosk() ? "window closed" : "time or window";
  const nlohmann::json out = summary(monotonic_ns());
  emit_event("stopped", {{"command", command_name(request_.purpose)}, {"summary", out}});
  std::cout << out.dump(2) << "\n";
  return 0;
}

// Stops the threads, then what the run did, for the log and for scenarios that check
// it against the truth (where every virtual object is at the end, among others).
void Appliance::stop_threads() {
  world_.drop.reset();
  {
    const std::lock_guard lock(world_.loop_mutex);
    world_.loop = nullptr;
  }
  if (dev_.tracker) dev_.tracker->stop();
  if (dev_.buttons) dev_.buttons->stop();
}

nlohmann::json Appliance::summary(TimeNs stopping) {
  stop_threads();
  const bool manipulating = world_.interaction != nullptr;
  world_.interaction.reset();
  const auto st = dev_.tracker->stats();
  nlohmann::json objects = nlohmann::json::object();
  for (std::size_t i = 0; running_the_kiosk() && i < world_.scene.virtual_objects.size(); ++i)
    objects[world_.scene.virtual_objects[i].name] = {{"pose_in_world", transform_json(world_.T_world_virtual[i])},
                                                     {"pointer", i == world_.manipulated && manipulating}};
  return {{"frames", frames_},
          {"seconds", 1e-9 * static_cast<double>(monotonic_ns() - start_ns_)},
          {"ended", ended_},
          {"stop_ms", 1e-6 * static_cast<double>(monotonic_ns() - stopping)},
          {"accepted", accepted_},
          {"tracker_reports", st.reports},
          {"tracker_connects", st.connects},
          {"tracker_disconnects", st.disconnects},
          {"tracker_rejected", st.rejected()},
          {"tracker_lost", st.lost},
          {"camera_frames", dev_.camera_frames},
          {"camera_stalls", dev_.camera_stalls},
          {"button_events", dev_.buttons ? dev_.buttons->stats().events : 0},
          {"buttons_library", dev_.buttons ? nlohmann::json(gpio::library_version()) : nullptr},
          {"snapshots", snapshots_taken_},
          {"snapshot_frames", snapshot_frames_},
          {"drops", world_.drops},
          {"objects", objects},
          {"state_dir", s_.state_dir}};
}

int run_appliance(ApplianceRequest request, const Settings& settings) {
  return Appliance(std::move(request), settings).run();
}

}  // namespace arkiosk::runtime
