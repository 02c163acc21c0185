#pragma once
// The appliance's configuration (/etc/arkiosk/arkiosk.toml): the settings struct and
// the schema that validates it. Initial values are the defaults.
#include <string>

#include "arkiosk/core/config.hpp"
#include "arkiosk/gpio/buttons.hpp"

namespace arkiosk::app {

struct Settings {
  std::string log_level = "info";
  std::string state_dir = "/var/lib/arkiosk";

  // Nominal camera before calibration: the image size and horizontal field of view.
  int camera_width = 640;
  int camera_height = 480;
  double camera_hfov_deg = 60.0;
  std::string camera_source = "libcamera";  // libcamera, file (camera.file), shm (camera.shm), or emulated (hil)
  std::string camera_id = "0";              // libcamera: the camera's id, or its index
  std::string camera_format = "NV12";       // libcamera: NV12, YUV420, BGR888, YUYV or MJPEG
  double camera_fps = 30.0;
  std::string camera_buffers = "camera";    // libcamera: the frames' memory: the camera's, or the display's
  std::string camera_file;                  // file: a video, an image, a %d pattern or a folder
  bool camera_loop = true;                  // file: play it again at the end
  std::string camera_shm;                   // shm: the shared camera's name, "/arkiosk-cam-1234"

  double render_near_m = 0.05;
  double render_far_m = 20.0;
  int render_depth_bits = 24;
  std::string render_occlusion = "model";  // model, depth, none
  std::string render_edges = "hard";       // hard, soft
  std::string render_output = "composite"; // composite, luma, alpha, depth
  double render_depth_bias_per_m = 0.0;
  double render_soft_ramp = 0.015;
  bool render_wireframe_real = false;
  bool render_show_bounds = false;

  std::string display_backend = "kms";     // kms, window, headless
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
  std::string physics_out_of_view = "free"; // free, collides
  std::string physics_points = "hierarchy"; // bbox, vertices, hierarchy
  std::string gravity_frame = "screen";     // screen (the paper's), world (the scene's frame)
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
