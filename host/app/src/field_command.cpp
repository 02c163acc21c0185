#include "arkiosk/app/field_command.hpp"

#include <atomic>
#include <chrono>
#include <csignal>
#include <iostream>
#include <mutex>
#include <numbers>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "arkiosk/app/calibration_state.hpp"
#include "arkiosk/app/camera_commands.hpp"
#include "arkiosk/app/field_calibration.hpp"
#include "arkiosk/app/inbox.hpp"
#include "arkiosk/app/menu_drawing.hpp"
#include "arkiosk/app/menu_events.hpp"
#include "arkiosk/control/control.hpp"
#include "arkiosk/app/render_commands.hpp"
#include "arkiosk/app/settings.hpp"
#include "arkiosk/app/test_emulation.hpp"
#include "arkiosk/calib/stored.hpp"
#include "arkiosk/core/camera.hpp"
#include "arkiosk/core/event_log.hpp"
#include "arkiosk/core/log.hpp"
#include "arkiosk/gpio/buttons.hpp"
#include "arkiosk/render/compositor.hpp"
#include "arkiosk/render/scene.hpp"
#include "arkiosk/render/text_overlay.hpp"
#include "arkiosk/tracker/stream.hpp"

namespace arkiosk::app {
namespace {

auto log() { return logger("field"); }

struct FieldRequest {
  std::string camera;          // a camera source (open_camera_source); default camera.source
  std::string scene = "table"; // where the registration's landmarks come from
  std::string object;          // the real object to register (default: the scene's first)
  std::string board = "9x6";
  double square_m = 0.025;
  double max_s = 0;            // 0: until the menu closes
  DisplayChoice display;
  TestEmulation emulation;     // test only
};

std::atomic<bool> stop_requested{false};
extern "C" void on_stop_signal(int) { stop_requested = true; }

}  // namespace

const render::SceneObject* real_object(const render::Scene& scene, const std::string& name) {
  for (const auto& o : scene.real)
    if (name.empty() || o.name == name) return &o;
  return nullptr;
}

Result<FieldCalibrationSetup> field_setup(const Settings& s, const render::Scene& scene, const std::string& object_name,
                                          const std::string& board_size, double square_m) {
  FieldCalibrationSetup setup;
  setup.state_dir = s.state_dir;
  setup.pivot_poses = s.field_pivot_poses;
  setup.distinct_deg = s.field_distinct_deg;
  auto board = calib::parse_board_size(board_size);
  if (!board) return tl::unexpected(board.error());
  setup.target.columns = board->first;
  setup.target.rows = board->second;
  setup.target.square_m = square_m;
  const render::SceneObject* object = real_object(scene, object_name);
  if (object == nullptr) return fail(Errc::not_found, fmt::format("the scene has no real object '{}'", object_name));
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

namespace {

int field_calibration(const FieldRequest& r, const Settings& s) {
  const auto failed = [](const Error& e) {
    log()->error("{}", e.message);
    return 1;
  };
  // A signal from here on stops the loop and lets everything close in order; the
  // default handlers come back on the way out.
  stop_requested = false;
  std::signal(SIGTERM, on_stop_signal);
  std::signal(SIGINT, on_stop_signal);
  struct RestoreSignals {
    ~RestoreSignals() {
      std::signal(SIGTERM, SIG_DFL);
      std::signal(SIGINT, SIG_DFL);
    }
  } restore_signals;
  // Declared first so that it goes last: the drivers close before their emulated devices.
  auto emulation = start_test_emulation_if_asked(r.emulation);
  if (!emulation) return failed(emulation.error());
  auto scene = render::load_named_scene(r.scene, scenes_dir());
  if (!scene) return failed(scene.error());
  auto setup = field_setup(s, *scene, r.object, r.board, r.square_m);
  if (!setup) return failed(setup.error());
  auto field = FieldCalibration::create(*setup);
  if (!field) return failed(field.error());
  MenuOptions menu_options;
  menu_options.countdown_s = s.menu_countdown_s;
  menu_options.min_camera_views = s.menu_camera_views;
  auto menu = Menu::create(menu_options);
  if (!menu) return failed(menu.error());

  Inbox<gpio::ButtonEvent> presses;
  auto buttons = gpio::GpioButtons::open(buttons_config(s), [&presses](const gpio::ButtonEvent& e) { presses.push(e); });
  if (!buttons) return failed({buttons.error().code, "buttons: " + buttons.error().message});
  Inbox<PointerSample> samples;
  tracker::TrackerStream stream({}, [&samples](const tracker::PoseReport& report, TimeNs t, TimeNs) {
    samples.push(control::pointer_sample_of(report, t));
  });
  auto camera = open_camera_source(r.camera, s);
  if (!camera) return failed(camera.error());
  const ImageSize size = (*camera)->size();
  auto screen = open_display(r.display, size, s);
  if (!screen) return failed(screen.error());
  // The landmark to touch and the registered wireframe are drawn from the scene's camera
  // (as `render show` draws): right for the scene's own emulated camera. Following the
  // tracked camera is the real-time loop's (issue #9).
  const bool emulated = r.camera.empty() ? s.camera_source == CameraSource::emulated : r.camera == name_of(CameraSource::emulated);
  const bool scene_camera = emulated && size.width == scene->size.width && size.height == scene->size.height;
  if (!scene_camera) {
    log()->warn("the camera ({}, {}x{}) is not scene {}'s emulated camera: no landmark or wireframe over the video",
                (*camera)->describe(), size.width, size.height, r.scene);
  }
  const Intrinsics intrinsics = scene_camera ? scene->intrinsics : nominal_intrinsics(size, s.camera_hfov_deg);
  auto compositor = render::Compositor::create(intrinsics, size, {s.render_near_m, s.render_far_m});
  if (!compositor) return failed(compositor.error());
  const render::SceneObject& object = *real_object(*scene, r.object);
  const std::size_t object_mesh = (*compositor)->add_mesh(object.mesh);
  auto model = CameraModel::create(intrinsics, size);
  if (!model) return failed(model.error());
  const Transform T_camera_world = scene->T_world_camera.inverse();
  auto drawing = MenuDrawing::create(size);
  if (!drawing) return failed(drawing.error());
  auto markers = render::TextOverlay::create(size);  // the camera flow's detected corners
  if (!markers) return failed(markers.error());

  log()->info("field calibration on {} with {}; press OK for the menu", (*screen).display->describe(),
              (*camera)->describe());
  emit_event("started", {{"command", "calibrate field"}, {"display", (*screen).display->describe()},
                         {"camera", (*camera)->describe()}, {"state_dir", s.state_dir}});
  const TimeNs start = monotonic_ns();
  TimeNs last_status = start;
  std::uint64_t frames = 0, frames_at_status = 0, reports_at_status = 0;
  std::uint64_t camera_frames_at_status = 0;
  std::vector<std::string> accepted;
  bool exit_menu = false;
  std::optional<camera::CapturedFrame> latest;
  MenuScreenEvents menu_events;
  while (!exit_menu && !stop_requested && !(*screen).display->close_requested()) {
    const TimeNs now = monotonic_ns();
    if (r.max_s > 0 && now - start > s_to_ns(r.max_s)) {
      log()->warn("--max-s {} reached", r.max_s);
      break;
    }
    auto frame = (*camera)->next(200'000'000);
    if (frame) {
      latest = std::move(*frame);
      field->on_camera_frame(latest->image, *menu);
    } else if (frame.error().code != Errc::timeout) {
      return failed(frame.error());
    }
    for (const gpio::ButtonEvent& e : presses.take()) menu->on_button(e);
    menu->on_tick(monotonic_ns());
    for (const PointerSample& p : samples.take()) field->on_pointer(p, *menu);
    for (auto commands = menu->take_commands(); !commands.empty(); commands = menu->take_commands()) {
      for (const MenuCommand& c : commands) {
        log()->info("menu: {}", to_string(c));
        emit_event("menu_command", {{"command", to_string(c)}});
        if (std::holds_alternative<menu::ExitMenu>(c)) exit_menu = true;
        if (const auto* a = std::get_if<menu::Accept>(&c)) accepted.emplace_back(to_string(a->flow));
      }
      field->carry_out(commands, *menu);
    }
    if (now - last_status >= 1'000'000'000) {  // the status screen's figures, once a second
      const double dt = 1e-9 * static_cast<double>(now - last_status);
      const auto st = stream.stats();
      const auto cam = (*camera)->status();
      MenuStatus status;
      status.tracker_hz = static_cast<double>(st.reports - reports_at_status) / dt;
      status.tracker_drops = st.lost;
      status.camera_fps = static_cast<double>(cam.frames - camera_frames_at_status) / dt;
      status.render_fps = static_cast<double>(frames - frames_at_status) / dt;
      field->fill_ages(status);
      menu->on_status(status);
      reports_at_status = st.reports;
      camera_frames_at_status = cam.frames;
      frames_at_status = frames;
      last_status = now;
    }
    const MenuView view = menu->view();
    menu_events.on_view(view, frames);
    render::Frame f;
    f.occlusion = render::Occlusion::none;
    if (latest) f.video = latest->image;
    if (view.overlay == Overlay::wireframe && scene_camera) {
      if (auto proposed = field->proposed_object()) {
        f.real.push_back({object_mesh, T_camera_world * *proposed});
        f.wireframe_real = true;
      }
    }
    if (auto ok = (*compositor)->render(f); !ok) return failed(ok.error());
    const double half = std::max(3.0, size.height / 240.0);
    for (const Vec2& corner : field->target_corners()) {
      (*markers)->fill({corner.x() - half, corner.y() - half, 2 * half, 2 * half}, {0.1f, 1.0f, 0.2f, 0.9f});
    }
    if (view.overlay == Overlay::landmark && scene_camera && view.landmark >= 0 &&
        view.landmark < static_cast<int>(scene->landmarks.size())) {
      // A square ring around the landmark to touch.
      const Vec3 p = T_camera_world * scene->landmarks[static_cast<std::size_t>(view.landmark)].p_world;
      if (auto px = model->project(p)) {
        const double ring = size.height / 40.0, t = std::max(2.0, size.height / 360.0);
        const render::Colour amber{1.0f, 0.75f, 0.1f, 1.0f};
        (*markers)->fill({px->x() - ring, px->y() - ring, 2 * ring, t}, amber);
        (*markers)->fill({px->x() - ring, px->y() + ring - t, 2 * ring, t}, amber);
        (*markers)->fill({px->x() - ring, px->y() - ring, t, 2 * ring}, amber);
        (*markers)->fill({px->x() + ring - t, px->y() - ring, t, 2 * ring}, amber);
      }
    }
    if (auto ok = (*markers)->draw((*compositor)->framebuffer()); !ok) return failed(ok.error());
    if (auto ok = (*drawing)->draw(view, (*compositor)->framebuffer()); !ok) return failed(ok.error());
    if (auto ok = (*screen).display->present((*compositor)->framebuffer(), size); !ok) return failed(ok.error());
    emit_event("frame_presented", {{"frame", frames},
                                   {"capture_ns", latest ? nlohmann::json(latest->t_ns) : nlohmann::json()},
                                   {"menu", to_string(view.screen)}});
    ++frames;
  }
  stream.stop();
  (*buttons)->stop();
  const auto st = stream.stats();
  nlohmann::json summary = {{"frames", frames},
                            {"seconds", 1e-9 * static_cast<double>(monotonic_ns() - start)},
                            {"accepted", accepted},
                            {"state_dir", s.state_dir},
                            {"tracker_reports", st.reports},
                            {"button_events", (*buttons)->stats().events},
                            {"buttons_library", gpio::library_version()},
                            {"ended", exit_menu ? "menu closed" : stop_requested ? "signal" : "time or window"}};
  emit_event("stopped", {{"command", "calibrate field"}, {"summary", summary}});
  std::cout << summary.dump(2) << "\n";
  return 0;
}

}  // namespace

void add_field_command(CLI::App& calibrate, const std::function<void(CLI::App*, Action)>& set_action) {
  auto r = std::make_shared<FieldRequest>();
  auto* f = calibrate.add_subcommand("field", "the field-calibration menu on the GPIO buttons, over the live video");
  f->add_option("--camera", r->camera, "the camera source: libcamera[:ID], file:PATH, shm:NAME or emulated "
                                       "(default: camera.source)");
  f->add_option("--scene", r->scene, "the scene whose landmarks the registration touches (file or name)")
      ->capture_default_str();
  f->add_option("--object", r->object, "the real object to register (default: the scene's first)");
  f->add_option("--board", r->board, "the chessboard's inner corners, COLUMNSxROWS")->capture_default_str();
  f->add_option("--square", r->square_m, "the chessboard's square, metres")
      ->check(CLI::Range(0.001, 1.0))->capture_default_str();
  f->add_option("--max-s", r->max_s, "stop after this many seconds (0: when the menu is closed)")
      ->check(CLI::Range(0.0, 1e6));
  add_display_options(*f, r->display);
  add_test_emulation_options(*f, r->emulation);
  set_action(f, [r](const Settings& s) { return field_calibration(*r, s); });
}

}  // namespace arkiosk::app
