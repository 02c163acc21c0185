#pragma once
// The appliance's one event loop (run_appliance), private to host/runtime. Its state is
// kept by what owns it, and each part lives in a file of its own:
//
//   DeviceState     the camera, the tracker and the buttons, and their watch  (appliance_devices.cpp)
//   WorldState      the scene, the calibration in use, where every object is,
//                   the pointer's real-time loop and the drops                (appliance_world.cpp)
//   FrameResources  the compositor, the HUD and the menu's drawing             (frame_builder.cpp)
//   ServiceState    the status figures, the log's status line, systemd        (service_report.cpp)
//
// and the loop itself, its start and its summary (appliance.cpp).
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "arkiosk/render/compositor.hpp"
#include "arkiosk/render/light_estimate.hpp"
#include "arkiosk/render/text_overlay.hpp"
#include "arkiosk/runtime/runtime.hpp"

namespace arkiosk::runtime {

struct DeviceState {
  DeviceWatch camera_watch{"Camera", 0}, tracker_watch{"Tracker", 0}, buttons_watch{"Buttons", 0};
  std::unique_ptr<camera::FrameSource> camera;
  TimeNs last_frame_ns = 0;
  std::optional<camera::CapturedFrame> latest;
  bool camera_stalled = false;  // the open camera has given no frame for a while
  std::uint64_t camera_frames = 0, camera_stalls = 0, camera_connects = 0, camera_losses = 0;
  Inbox<gpio::ButtonEvent> presses;
  std::unique_ptr<gpio::GpioButtons> buttons;
  Inbox<control::PointerSample> samples;
  std::unique_ptr<tracker::TrackerStream> tracker;
};

struct WorldState {
  render::Scene scene;       // as the scene file has it
  render::Scene registered;  // with the calibration's real poses
  field::CalibrationState calibration;
  DepthMap collision_depth;  // the registered models from the scene's camera
  std::size_t manipulated = 0;
  std::vector<Transform> T_world_virtual;  // where each virtual object is now
  std::vector<Transform> T_world_real;     // where each real object is now (tracked ones move)
  bool objects_tracked = false;            // the object receiver placed the tracked ones this frame
  Transform T_world_camera = Transform::Identity();
  bool camera_tracked = false;
  TimeNs camera_ahead_ns = 0;  // how far the camera pose was predicted past the newest report
  std::mutex loop_mutex;       // guards loop against the tracker's listener
  control::RealtimeLoop* loop = nullptr;
  std::unique_ptr<control::Interaction> interaction;
  control::ObjectPose pointer_pose;  // the loop's, as this frame began
  std::unique_ptr<control::DropJob> drop;
  nlohmann::json drops = nlohmann::json::array();  // each drop's outcomes, for the summary
  std::vector<std::string> incident_lines;  // calibration documents set aside, for the banner
  TimeNs incidents_until_ns = 0;
};

struct FrameResources {
  std::optional<OpenedDisplay> screen;
  std::unique_ptr<render::Compositor> compositor;
  std::vector<std::size_t> real_meshes, virtual_meshes;
  std::optional<CameraModel> model;
  std::unique_ptr<field::MenuDrawing> drawing;
  std::unique_ptr<render::TextOverlay> overlay;
  std::size_t banner_font = 0;
  DepthMap occlusion_depth;
  render::LightEstimator light;  // light.estimate: the room's light from the camera frames
  std::uint64_t light_frame = 0;  // the camera frame last measured
  bool import_refusal_told = false;
  // Motion to photon: when a frame is on screen, from its start and from its late pose sample.
  control::PresentationEstimate from_start, from_late;
  TimeNs started_ns = 0, late_sample_ns = 0;
};

struct ServiceState {
  ServiceNotifier notifier;             // systemd's NOTIFY_SOCKET, when it runs us
  std::optional<LoopWatchdog> watchdog;  // when systemd asked for WATCHDOG=1
  TimeNs last_menu_status_ns = 0, last_log_ns = 0;
  std::uint64_t frames_at_status = 0, reports_at_status = 0, camera_frames_at_status = 0, frames_at_log = 0;
  bool stalled_for_test = false;
};

class Appliance {
 public:
  Appliance(ApplianceRequest r, const Settings& s) : request_(std::move(r)), s_(s) {}
  // The threads stop before the state they write to goes, on every way out.
  ~Appliance() { stop_threads(); }
  Appliance(const Appliance&) = delete;
  Appliance& operator=(const Appliance&) = delete;
  int run();

 private:
  bool running_the_kiosk() const { return request_.purpose == Purpose::run; }
  // appliance.cpp
  Status set_up();
  Status load_world();
  void restore_preferences();
  Status create_menu();
  Status turn(TimeNs now);
  void stop_threads();
  nlohmann::json summary(TimeNs stopping);
  // appliance_devices.cpp
  Status open_devices_at_start();
  void watch_devices(TimeNs now);
  void watch_camera(TimeNs now);
  void watch_buttons(TimeNs now);
  void follow_tracker(TimeNs now);
  Status next_frame(TimeNs now);
  void camera_lost(TimeNs now, const std::string& why);
  std::optional<Transform> receiver_at_frame(tracker::Receiver receiver, TimeNs* ahead_ns = nullptr) const;
  // appliance_world.cpp
  Status reload_calibration();
  Status field_calibration_view();
  void use_registered(render::Scene registered);
  void note_calibration();
  Status start_manipulation();
  void carry_out(std::vector<field::MenuCommand> commands);
  void start_drop();
  void collect_drop(TimeNs now);
  void save_preferences();
  void place_objects(TimeNs now);
  void took_pointer_pose(const control::ObjectPose& pose, TimeNs now);
  // frame_builder.cpp
  Status create_frame_resources();
  Status add_meshes();
  Status draw(TimeNs now);
  render::Frame frame_of(const field::MenuView& view, const Transform& T_camera_world, TimeNs now);
  render::Lighting lighting_of(const render::Frame& f, const Transform& T_camera_world);
  Transform pointer_object_at(const control::ObjectPose& pose, TimeNs at_ns) const;
  void sample_pointer_late(std::vector<render::Instance>& virtual_objects, const Transform& T_camera_world);
  void draw_markers(const field::MenuView& view, const Transform& T_camera_world);
  std::vector<std::string> banner_lines(TimeNs now);
  void draw_banner(const std::vector<std::string>& lines);
  void take_snapshots(TimeNs now);
  // service_report.cpp
  void start_service();
  void service_ready();
  void update_status(TimeNs now);
  void log_status(TimeNs now);
  void feed_watchdog(TimeNs now);

  ApplianceRequest request_;
  Settings s_;
  ImageSize size_;
  std::optional<StateStore> store_;
  DeviceState dev_;
  WorldState world_;
  FrameResources frame_;
  ServiceState service_;
  std::optional<SnapshotSchedule> snapshots_;
  nlohmann::json snapshots_taken_ = nlohmann::json::object();
  nlohmann::json snapshot_frames_ = nlohmann::json::object();  // which frame, captured when
  std::optional<field::Menu> menu_;
  std::optional<field::FieldCalibration> field_;
  field::MenuScreenEvents menu_events_;
  render::Occlusion occlusion_ = render::Occlusion::model;
  render::OutputMode output_ = render::OutputMode::composite;
  bool scene_camera_ = true;  // the camera is the scene's own: landmarks and wireframes line up
  std::vector<std::string> accepted_;  // the flows accepted, in order
  bool menu_closed_ = false;
  TimeNs start_ns_ = 0;
  std::uint64_t frames_ = 0;
  std::string ended_ = "signal";
};

}  // namespace arkiosk::runtime
