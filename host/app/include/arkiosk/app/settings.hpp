#pragma once
// The appliance's configuration (/etc/arkiosk/arkiosk.toml): the settings struct and
// the schema that validates it. Initial values are the defaults.
#include <string>

#include "arkiosk/camera/libcamera_source.hpp"
#include "arkiosk/core/config.hpp"
#include "arkiosk/core/enum_names.hpp"
#include "arkiosk/gpio/buttons.hpp"
#include "arkiosk/physics/depth_collision.hpp"
#include "arkiosk/physics/gravity.hpp"
#include "arkiosk/render/modes.hpp"

namespace arkiosk::app {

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

  // The field-calibration flows (app/field_calibration.hpp).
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

}  // namespace arkiosk::app
