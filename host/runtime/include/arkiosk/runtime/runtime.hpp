#pragma once
// host/runtime: the appliance running (paper, Fig. 2's whole loop). It reads the
// configuration (Settings), opens the devices and watches them (camera, tracker,
// buttons, display), keeps the world's state (the calibration in use, where every
// object is), builds each frame (video, occlusion, virtual objects, the HUD and the
// menu), reports to systemd, and runs the one event loop that `arkiosk run`, the demo
// (through `run`) and `arkiosk calibrate field` share (run_appliance, at the end).
#include <cstdint>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "arkiosk/camera/frame_source.hpp"
#include "arkiosk/camera/libcamera_source.hpp"
#include "arkiosk/control/control.hpp"
#include "arkiosk/core/config.hpp"
#include "arkiosk/core/enum_names.hpp"
#include "arkiosk/core/error.hpp"
#include "arkiosk/core/time.hpp"
#include "arkiosk/display/display.hpp"
#include "arkiosk/field/field.hpp"
#include "arkiosk/gpio/buttons.hpp"
#include "arkiosk/physics/depth_collision.hpp"
#include "arkiosk/physics/gravity.hpp"
#include "arkiosk/render/gl_context.hpp"
#include "arkiosk/render/modes.hpp"
#include "arkiosk/render/scene.hpp"
#include "arkiosk/render/video_frame.hpp"
#include "arkiosk/tracker/stream.hpp"

namespace arkiosk::runtime {

// The appliance's configuration (/etc/arkiosk/arkiosk.toml): the settings struct and
// the schema that validates it. Initial values are the defaults.
// The appliance's own modes, named as the configuration names them (core/enum_names.hpp);
// the others are the rooms' (render::Occlusion, physics::OutOfView, ...).
//
// Where frames come from: a libcamera camera, a file replayed as a camera, a shared-memory
// camera, or the emulated world (the shared camera arkiosk-emulate names; test builds).
enum class CameraSource { libcamera, file, shm, emulated };
inline constexpr EnumName<CameraSource> kCameraSourceNames[] = {
    {CameraSource::libcamera, "libcamera", "libcamera"},
    {CameraSource::file, "file", "File"},
    {CameraSource::shm, "shm", "Shared memory"},
    {CameraSource::emulated, "emulated", "Emulated"},
};
constexpr std::span<const EnumName<CameraSource>> enum_names(CameraSource) { return kCameraSourceNames; }
// The libcamera frames' memory: the camera's own, or the KMS display card's dumb buffers.
enum class CameraBuffers { camera, display };
inline constexpr EnumName<CameraBuffers> kCameraBuffersNames[] = {
    {CameraBuffers::camera, "camera", "Camera's"},
    {CameraBuffers::display, "display", "Display's"},
};
constexpr std::span<const EnumName<CameraBuffers>> enum_names(CameraBuffers) { return kCameraBuffersNames; }
// Where frames go.
enum class DisplayBackend { kms, window, headless };
inline constexpr EnumName<DisplayBackend> kDisplayBackendNames[] = {
    {DisplayBackend::kms, "kms", "KMS"},
    {DisplayBackend::window, "window", "Window"},
    {DisplayBackend::headless, "headless", "Headless"},
};
constexpr std::span<const EnumName<DisplayBackend>> enum_names(DisplayBackend) { return kDisplayBackendNames; }

struct Settings {
  std::string log_level = "info";
  std::string state_dir = "/var/lib/arkiosk";

  // Nominal camera before calibration: the image size and horizontal field of view.
  int camera_width = 640;
  int camera_height = 480;
  double camera_hfov_deg = 60.0;
  CameraSource camera_source = CameraSource::libcamera;  // file: camera.file; shm: camera.shm
  std::string camera_id = "0";              // libcamera: the camera's id, or its index
  camera::CaptureFormat camera_format = camera::CaptureFormat::nv12;  // libcamera
  double camera_fps = 30.0;
  CameraBuffers camera_buffers = CameraBuffers::camera;  // libcamera
  std::string camera_file;                  // file: a video, an image, a %d pattern or a folder
  bool camera_loop = true;                  // file: play it again at the end
  std::string camera_shm;                   // shm: the shared camera's name, "/arkiosk-cam-1234"

  double render_near_m = 0.05;
  double render_far_m = 20.0;
  int render_depth_bits = 24;
  render::Occlusion render_occlusion = render::Occlusion::model;
  render::OcclusionEdge render_edges = render::OcclusionEdge::hard;
  render::OutputMode render_output = render::OutputMode::composite;
  double render_depth_bias_per_m = 0.0;
  double render_soft_ramp = 0.015;
  bool render_wireframe_real = false;
  bool render_show_bounds = false;
  bool render_shadows = true;          // the virtual objects' shadows on the real surfaces
  double render_shadow_opacity = 0.5;  // a full shadow's darkening

  // The light glTF models are shaded by: estimated from each camera frame, or fixed.
  bool light_estimate = true;
  double light_time_constant_s = 0.5;  // estimate: smoothing, 63 % of a change after this long
  double light_intensity = 1.0;        // fixed: times the room's light (also the estimate before the first frame)
  double light_temperature_k = 6504.0; // fixed: the light's colour temperature

  DisplayBackend display_backend = DisplayBackend::kms;
  std::string display_device;              // KMS: empty = the first card with a connected output
  std::string display_connector = "auto";  // KMS: e.g. "HDMI-A-1"
  std::string display_mode = "auto";       // KMS: "auto", "1280x720" or "1280x720@60"
  std::string display_frames;              // headless: PNG pattern such as "out/frame-%06d.png"
  std::string display_video;               // headless: an .mp4 / .mkv / .avi to write
  double display_fps = 30.0;               // headless video: frames per second

  // Depth-based collision (paper, 6.1) and gravity (6.2), for `arkiosk drop` and the demo
  // (the appliance's loops take them with issue #9).
  double physics_tolerance_m = 0.002;       // a point is behind when Z > depth + this
  double physics_vote_fraction = 0.0;       // collides when this share of points is behind (0: any)
  physics::OutOfView physics_out_of_view = physics::OutOfView::free;
  physics::PointSet::Kind physics_points = physics::PointSet::Kind::hierarchy;
  physics::GravityFrame gravity_frame = physics::GravityFrame::screen;
  double gravity_x = 0.0, gravity_y = 1.0, gravity_z = 0.0;

  // The menu's four buttons (drivers/gpio): one chip, each line by name or offset.
  std::string buttons_chip = "gpiochip0";
  std::string buttons_up = "BTN_UP", buttons_down = "BTN_DOWN", buttons_ok = "BTN_OK", buttons_back = "BTN_BACK";
  bool buttons_active_low = true;
  double buttons_debounce_ms = 20.0;
  double buttons_long_press_ms = 1000.0;   // Back held: to the top menu
  double buttons_repeat_delay_ms = 500.0;  // Up/Down held: auto-repeat
  double buttons_repeat_interval_ms = 150.0;

  // The field-calibration flows (field/field.hpp).
  double menu_countdown_s = 3.0;        // before the pointer's pivot collection
  int menu_camera_views = 3;            // views before "Solve" is offered
  int field_pivot_poses = 60;           // distinct pointer poses to collect
  double field_distinct_deg = 3.0;      // apart from every pose kept
  std::string field_board = "9x6";      // the camera flow's chessboard: inner corners, COLUMNSxROWS
  double field_square_m = 0.025;        // and its square
  // What the appliance knows of the real world (`arkiosk run`): the registered real
  // models and the virtual objects, as a scene file or one of the paper's scenes.
  std::string world_scene = "table";
  std::string world_object = "table";   // the real object the field registration registers (absent: the first)
  std::string world_manipulate;         // the virtual object the pointer moves ("": the scene's first)
  // The appliance's own rhythm.
  double appliance_status_interval_s = 10.0;  // a status line in the log this often
  double appliance_retry_s = 1.0;             // a missing device is looked for again this often
};

// The button driver's configuration from the [buttons] table: Up and Down auto-repeat,
// Back has the long press, OK neither.
gpio::ButtonsConfig buttons_config(const Settings& settings);

inline constexpr const char* kDefaultConfigPath = "/etc/arkiosk/arkiosk.toml";

// Binds every key to `settings`; the schema must not outlive it.
void bind_settings(ConfigSchema& schema, Settings& settings);

// Checks that hold across keys (near < far); names both keys.
Status validate_settings(const Settings& settings, std::string_view source);

// Where a scene named without a path (`--scene table`) is found: the build's
// ARKIOSK_SCENES_DIR, the source tree's hil/scenes in a test build and
// /usr/share/arkiosk/scenes in the box's. One file carries the path, so that builds that
// differ only in it share every other object (the box build's ccache hits).
const char* scenes_dir();

// Whether one of the appliance's devices (camera, tracker, buttons) is there, and when to
// look for it again. A kiosk must come up with a device unplugged, say on screen what is
// missing, and pick the device up when it appears, without spinning on a dead one: a
// missing device is tried again every retry interval, never more often.
//
// Pure: time comes in with each call (CLOCK_MONOTONIC), so it is unit-tested by itself.
class DeviceWatch {
 public:
  // `name` is for people ("Tracker"); a retry interval below 10 ms is taken as 10 ms.
  DeviceWatch(std::string name, TimeNs retry_ns);

  // Whether to try to open it now: missing, and never tried or last tried a retry
  // interval ago.
  bool due(TimeNs now_ns) const;
  // It opened (or reported itself connected).
  void up(TimeNs now_ns);
  // An open failed, or it went away: `why` names what was wrong. The next try is one
  // retry interval from now.
  void down(TimeNs now_ns, std::string why);

  bool present() const { return present_; }
  const std::string& name() const { return name_; }
  const std::string& why() const { return why_; }   // the last failure
  std::uint64_t attempts() const { return attempts_; }  // failed tries since it was last up
  std::uint64_t changes() const { return changes_; }    // up <-> down transitions
  TimeNs since_ns() const { return since_ns_; }          // of the current state

 private:
  std::string name_;
  TimeNs retry_ns_;
  bool present_ = false;
  bool tried_ = false;
  TimeNs last_try_ns_ = 0;
  TimeNs since_ns_ = 0;
  std::string why_ = "not opened yet";
  std::uint64_t attempts_ = 0;
  std::uint64_t changes_ = 0;
};

// What the screen says about the missing ones, one line each, in order: "Tracker missing:
// <why>. Retrying." Empty when all are there.
std::vector<std::string> missing_lines(std::span<const DeviceWatch* const> watches);

// What a driver's thread (the buttons', the tracker's) hands to the app's menu thread:
// pushed one at a time, taken all at once. A mutex suffices here: neither side is the
// real-time loop, which has its own lock-free queue (core/spsc_queue.hpp).
template <class T>
class Inbox {
 public:
  void push(const T& v) {
    const std::lock_guard lock(mutex_);
    items_.push_back(v);
  }
  std::vector<T> take() {
    const std::lock_guard lock(mutex_);
    return std::exchange(items_, {});
  }

 private:
  std::mutex mutex_;
  std::vector<T> items_;
};

// The appliance's side of systemd's service protocol (sd_notify(3)): READY=1 once it is
// up, WATCHDOG=1 while it is healthy, STOPPING=1 on the way out, STATUS= for
// `systemctl status`. The protocol is one datagram to the AF_UNIX socket named by
// NOTIFY_SOCKET, which systemd documents as a stable interface for other
// implementations; a dozen lines of our own spare the box a libsystemd dependency and
// run the same outside systemd (no NOTIFY_SOCKET: nothing is sent).
//
// LoopWatchdog decides when to feed: the render loop asks it once a frame, so a
// stalled render loop feeds nothing, and it feeds only if the real-time loop has
// ticked since the previous check (half an interval earlier). systemd then restarts a
// service whose either loop hangs.
class ServiceNotifier {
 public:
  // From NOTIFY_SOCKET (a path, or "@name" for the abstract namespace) and WATCHDOG_USEC
  // (honoured only when WATCHDOG_PID is unset or this process's). Unset: disabled.
  // A NOTIFY_SOCKET too long for a socket address is an error naming it.
  static Result<ServiceNotifier> from_environment();
  ServiceNotifier() = default;  // disabled
  ~ServiceNotifier();
  ServiceNotifier(ServiceNotifier&& other) noexcept;
  ServiceNotifier& operator=(ServiceNotifier&& other) noexcept;

  bool enabled() const { return fd_ >= 0; }
  // How often systemd expects WATCHDOG=1, if it asked for it.
  std::optional<TimeNs> watchdog_interval() const { return watchdog_ns_; }
  // Sends "KEY=value\n..." lines in one datagram, without blocking; fails naming the
  // socket and errno (EAGAIN when systemd's queue is full: the message is dropped).
  Status send(std::string_view message) const;

 private:
  int fd_ = -1;
  std::string address_;  // as NOTIFY_SOCKET gave it, for messages
  std::optional<TimeNs> watchdog_ns_;
};

// Feeds the watchdog at half its interval, and only while the real-time loop is alive:
// each due check compares the loop's tick count with the previous due check's.
class LoopWatchdog {
 public:
  enum class Decision { not_due, feed, withhold };
  explicit LoopWatchdog(TimeNs interval_ns) : period_ns_(interval_ns / 2) {}
  // Called from the render loop. `realtime_ticks`: the real-time loop's tick count, or
  // nullopt while it is not meant to run (no pointer calibration yet). A due check
  // whose count has not moved since the previous one withholds the feed.
  Decision check(TimeNs now, std::optional<std::uint64_t> realtime_ticks);
  std::uint64_t fed() const { return fed_; }
  std::uint64_t withheld() const { return withheld_; }
  // The last due check withheld the feed: the real-time loop is not ticking.
  bool withholding() const { return withholding_; }

 private:
  TimeNs period_ns_;
  TimeNs last_check_ns_ = 0;
  std::optional<std::uint64_t> last_ticks_;
  std::uint64_t fed_ = 0, withheld_ = 0;
  bool withholding_ = false;
};

// Snapshots: frames of a run kept as PNGs when something happens, so that the paper's
// figures come out of the real appliance (`arkiosk run --snapshot`, which `arkiosk demo`
// uses). Each is asked for as NAME=TRIGGER[+DELAY_S][,wireframe]:
//
//   fig-5.1=3           3 s after the first camera frame
//   fig-6.2=rest+0.5    0.5 s after the dropped objects have all come to rest
//   fig-6.1=blocked+0.3 0.3 s after the pointer's object was first stopped by the real world
//   verdict=verdict+0.5 0.5 s after a field calibration's verdict screen was first shown
//   fig-4.1=2,wireframe the registered real models drawn as a wireframe in that frame
//
// NAME is the file's stem: letters, digits, '.', '-' and '_'. Pure: parsed and scheduled
// here, drawn and written by the appliance.
enum class SnapshotTrigger { time, rest, blocked, verdict };

struct SnapshotSpec {
  std::string name;
  SnapshotTrigger trigger = SnapshotTrigger::time;
  double delay_s = 0;  // after the trigger (for time: after the first camera frame)
  bool wireframe = false;
};

// Fails naming the spec and what is wrong with it.
Result<SnapshotSpec> parse_snapshot(std::string_view spec);

// Which snapshots are due, frame by frame. Events come in with their times; a snapshot
// whose trigger never happens is never due.
class SnapshotSchedule {
 public:
  // Fails on a name given twice.
  static Result<SnapshotSchedule> create(std::vector<SnapshotSpec> specs);
  void on_first_frame(TimeNs t_ns) { mark(first_frame_, t_ns); }
  void on_rest(TimeNs t_ns) { mark(rest_, t_ns); }
  void on_blocked(TimeNs t_ns) { mark(blocked_, t_ns); }
  void on_verdict(TimeNs t_ns) { mark(verdict_, t_ns); }
  // The snapshots due at now (each once), in the order asked.
  std::vector<SnapshotSpec> due(TimeNs now_ns);
  // Whether the frame drawn at now_ns is to carry the wireframe (a wireframe snapshot is due).
  bool wireframe_due(TimeNs now_ns) const;
  bool all_taken() const { return taken_.size() == specs_.size(); }
  bool empty() const { return specs_.empty(); }

 private:
  explicit SnapshotSchedule(std::vector<SnapshotSpec> specs) : specs_(std::move(specs)) {}
  static void mark(std::optional<TimeNs>& at, TimeNs t) {
    if (!at) at = t;
  }
  std::optional<TimeNs> when(const SnapshotSpec& s) const;
  std::vector<SnapshotSpec> specs_;
  std::vector<std::string> taken_;
  std::optional<TimeNs> first_frame_, rest_, blocked_, verdict_;
};

// The devices, opened from the configuration; each fails naming what was wrong.
//
// The camera source `name` names ("libcamera[:ID]", "file:PATH", "shm:NAME", "emulated"),
// or the configured one (camera.*) when it is empty. `screen`: the display the frames go
// to, whose buffers libcamera's frames live in when camera.buffers is "display" (a
// command without one uses the camera's own).
Result<std::unique_ptr<camera::FrameSource>> open_camera_source(const std::string& name, const Settings& s,
                                                               const display::Display* screen = nullptr);
// Where frames go: empty fields fall back to the configured display.* keys.
struct DisplayChoice {
  std::optional<DisplayBackend> backend;
  std::string device, connector, mode, frames_pattern, video;
};
struct OpenedDisplay {
  std::unique_ptr<render::HeadlessGl> headless;  // the GL context of a headless display
  std::unique_ptr<display::Display> display;     // destroy before `headless`
};
// Opens the display for frames of `size`. A window or KMS output makes its own GL
// context current; a headless one gets a surfaceless context, current on this thread.
Result<OpenedDisplay> open_display(const DisplayChoice& choice, ImageSize size, const Settings& s);
// How the camera's frames reached the GPU (imported, uploaded, refused and why), as the
// status events and `render show`'s result report it.
nlohmann::json video_path_json(const render::VideoPathStats& path);
// The four buttons on buttons.chip; `on_event` runs on the driver's thread.
Result<std::unique_ptr<gpio::GpioButtons>> open_buttons(const Settings& s, gpio::GpioButtons::Listener on_event);
// The USB tracker's reader thread: it finds the tracker when it comes and reconnects by
// itself; `on_report` runs on that thread for every accepted report.
std::unique_ptr<tracker::TrackerStream> open_tracker(tracker::TrackerStream::Listener on_report);

// What the configuration asks of the rooms below it, which read none themselves.
//
// The drop's collision test and gravity ([physics], [gravity]: the world's down carried
// into the scene camera's axes when gravity.frame is world); its object is the caller's.
control::DropRequest drop_request(const render::Scene& scene, const Settings& settings);
// The scene's real object by name (the first one for an empty name); null when none.
const render::SceneObject* real_object(const render::Scene& scene, const std::string& name);
// The field flows' setup ([field], state.dir, world.object) for `scene`: the landmarks of
// the object's model (the scene's world landmarks carried into the model's frame by its
// nominal pose), the chessboard, and the tracker's place in the room (stored, else the
// scene's rig). Fails naming a missing object, a bad board, or the store.
Result<field::FieldCalibrationSetup> field_setup(const Settings& s, const render::Scene& scene);

// The appliance's one event loop. Each turn: the devices watched (a missing or lost one
// is named on screen and looked for again every appliance.retry_s), the newest camera
// frame, the buttons into the menu, the pointer samples into the field flows, the
// menu's commands carried out, the status figures, one frame built and presented, the
// watchdog fed. It ends on SIGTERM or SIGINT (within a frame), the window closing,
// --max-s, or as the purpose says; prints a JSON summary on stdout and returns the exit
// status (0; 1 when it could not start or a frame could not be drawn).
//
//   run                the kiosk (world.*): the registered real models occlude the
//                      virtual objects, the pointer moves one of them through the
//                      real-time loop, Drop objects lets the others fall; the devices
//                      may all be missing at the start.
//   field_calibration  the field menu alone (`calibrate field`): the camera and the
//                      buttons must open at the start; no virtual objects; the landmark
//                      and the wireframe drawn from the scene's camera when the camera is
//                      the scene's emulated one; it ends when the menu is closed.
enum class Purpose { run, field_calibration };

struct ApplianceRequest {
  Purpose purpose = Purpose::run;
  std::string camera;  // a camera source (open_camera_source); default camera.source
  double max_s = 0;    // 0: until a signal (or the menu closes)
  DisplayChoice display;
  std::vector<std::string> snapshots;  // NAME=TRIGGER specs (SnapshotSpec)
  std::string snapshot_dir = ".";
  bool exit_after_snapshots = false;
  double stall_realtime_at_s = 0;      // test only: the real-time loop hangs this long after the start
  std::shared_ptr<void> emulation;     // test only: emulated devices, dropped after the drivers close
};

int run_appliance(ApplianceRequest request, const Settings& settings);

}  // namespace arkiosk::runtime
