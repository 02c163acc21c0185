#include "arkiosk/runtime/runtime.hpp"

#include <iterator>
#include <string>
#include <vector>

#include "arkiosk/core/depth.hpp"
#include "arkiosk/core/log.hpp"

namespace arkiosk::runtime {

namespace {

// [log], [state].
void bind_general(ConfigSchema& schema, Settings& s) {
  schema.add_string("log.level", &s.log_level,
                    std::vector<std::string>(std::begin(kLogLevels), std::end(kLogLevels)),
                    "level of every module's logger");
  schema.add_string("state.dir", &s.state_dir, {},
                    "directory of the calibration state: versioned JSON, written atomically");
}

// [camera]: the camera and its nominal model before calibration.
void bind_camera(ConfigSchema& schema, Settings& s) {
  schema.add_integer("camera.width", &s.camera_width, 16, 8192, "camera image width in pixels");
  schema.add_integer("camera.height", &s.camera_height, 16, 8192,
                     "camera image height in pixels");
  schema.add_real("camera.hfov_deg", &s.camera_hfov_deg, 1.0, 170.0,
                  "nominal horizontal field of view before calibration, degrees");
  schema.add_enum("camera.source", &s.camera_source,
                  "where frames come from: the libcamera camera, a file replayed as a camera, a shared-memory "
                  "camera (camera.shm), or the emulated world (the shared camera arkiosk-emulate names)");
  schema.add_string("camera.id", &s.camera_id, {}, "libcamera: the camera's id, or its index in 'arkiosk camera list'");
  schema.add_enum("camera.format", &s.camera_format,
                  "libcamera: the viewfinder's pixel format (BGR888 is R,G,B in memory; the renderer samples YUV, a USB "
                  "webcam's YUYV included, itself; a webcam's MJPEG is decoded on the CPU)");
  schema.add_real("camera.fps", &s.camera_fps, 1.0, 240.0, "frames per second asked of the camera, or a file's pace");
  schema.add_enum("camera.buffers", &s.camera_buffers,
                  "libcamera: where frames live: the camera's own memory, or dumb buffers of the KMS display's card "
                  "that the camera fills (zero-copy on a GPU that cannot import the camera's memory, such as "
                  "virtio-gpu; arkiosk run and render show only)");
  schema.add_string("camera.file", &s.camera_file, {},
                    "file: a video, an image, a printf pattern with %d, or a folder of images");
  schema.add_bool("camera.loop", &s.camera_loop, "file: start again at the end");
  schema.add_string("camera.shm", &s.camera_shm, {},
                    "shm: the shared-memory camera's name, such as /arkiosk-cam-1234");
}

// [render]: the compositor's modes.
void bind_render(ConfigSchema& schema, Settings& s) {
  schema.add_real("render.near_m", &s.render_near_m, 0.001, 100.0, "near clip plane, metres");
  schema.add_real("render.far_m", &s.render_far_m, 0.01, 10000.0, "far clip plane, metres");
  schema.add_integer("render.depth_bits", &s.render_depth_bits, 16, 32,
                     "depth-buffer precision in bits: 16, 24 or 32");
  schema.add_enum("render.occlusion", &s.render_occlusion,
                  "how real objects hide virtual ones: registered models, a depth map, or not at all");
  schema.add_enum("render.edges", &s.render_edges,
                  "occlusion edges: the paper's per-pixel test, or blended over a depth ramp");
  schema.add_enum("render.output", &s.render_output,
                  "video plus virtual, luma key or premultiplied alpha key for a mixer, or the depth view");
  schema.add_real("render.depth_bias_per_m", &s.render_depth_bias_per_m, 0.0, 0.5,
                  "depth-based: the real surface pushed back by this fraction of its distance");
  schema.add_real("render.soft_ramp", &s.render_soft_ramp, 0.001, 0.2,
                  "soft edges: the blend's depth ramp as a fraction of the distance");
  schema.add_bool("render.wireframe_real", &s.render_wireframe_real,
                  "draw the registered real models as a wireframe (checks registration, Fig. 4.1)");
  schema.add_bool("render.show_bounds", &s.render_show_bounds, "draw the virtual objects' bounding boxes");
  schema.add_bool("render.shadows", &s.render_shadows,
                  "the virtual objects cast shadows on the real surfaces (composite and alpha key; a luma key cannot carry them)");
  schema.add_real("render.shadow_opacity", &s.render_shadow_opacity, 0.0, 1.0,
                  "how much a full shadow darkens the real surface");
}

// [light]: the light glTF models are shaded by (docs/models.md).
void bind_light(ConfigSchema& schema, Settings& s) {
  schema.add_bool("light.estimate", &s.light_estimate,
                  "estimate the room's brightness and colour temperature from each camera frame; off: fixed below");
  schema.add_real("light.time_constant_s", &s.light_time_constant_s, 0.0, 60.0,
                  "estimate: smoothing over time, seconds to 63 % of a change (0: none)");
  schema.add_real("light.intensity", &s.light_intensity, 0.0, 10.0,
                  "fixed light: times the room's default light");
  schema.add_real("light.temperature_k", &s.light_temperature_k, 1667.0, 25000.0,
                  "fixed light: colour temperature in kelvin (6504: daylight, sRGB's white; 2856: tungsten)");
}

// [display]: where frames go.
void bind_display(ConfigSchema& schema, Settings& s) {
  schema.add_enum("display.backend", &s.display_backend,
                  "where frames go: the display by DRM/KMS, a desktop window, or files");
  schema.add_string("display.device", &s.display_device, {},
                    "KMS: the DRM device; empty takes the first /dev/dri/card* with a connected output");
  schema.add_string("display.connector", &s.display_connector, {},
                    "KMS: the connector by name (such as HDMI-A-1), or auto for the first connected");
  schema.add_string("display.mode", &s.display_mode, {},
                    "KMS: auto (the preferred mode), WIDTHxHEIGHT or WIDTHxHEIGHT@HZ");
  schema.add_string("display.frames", &s.display_frames, {},
                    "headless: PNG path pattern with a %d for the frame number; empty writes none");
  schema.add_string("display.video", &s.display_video, {},
                    "headless: a video file (.mp4, .mkv or .avi) to write; empty writes none");
  schema.add_real("display.fps", &s.display_fps, 1.0, 240.0, "headless video: frames per second");
}

// [physics], [gravity]: collision with the real world and the fall (paper, 6.1 and 6.2).
void bind_physics(ConfigSchema& schema, Settings& s) {
  schema.add_real("physics.tolerance_m", &s.physics_tolerance_m, 0.0, 1.0,
                  "depth collision: a point collides when its Z lies more than this behind the depth map, metres");
  schema.add_real("physics.vote_fraction", &s.physics_vote_fraction, 0.0, 0.99,
                  "depth collision: the object collides when more than this share of its points does (0: any one)");
  schema.add_enum("physics.out_of_view", &s.physics_out_of_view,
                  "depth collision: points outside the image never collide, or count as colliding (keeps "
                  "objects in view)");
  schema.add_enum("physics.points", &s.physics_points,
                  "depth collision: test the bounding box's corners (the paper), every mesh vertex, or the "
                  "vertices through a hierarchy of boxes");
  schema.add_enum("gravity.frame", &s.gravity_frame,
                  "gravity's frame: screen (x right, y down, z into the screen; the paper's) or the world's");
  schema.add_real("gravity.x", &s.gravity_x, -1e3, 1e3, "gravity's direction, x (any length but zero)");
  schema.add_real("gravity.y", &s.gravity_y, -1e3, 1e3, "gravity's direction, y");
  schema.add_real("gravity.z", &s.gravity_z, -1e3, 1e3, "gravity's direction, z");
}

// [buttons]: the menu's four GPIO buttons.
void bind_buttons(ConfigSchema& schema, Settings& s) {
  schema.add_string("buttons.chip", &s.buttons_chip, {},
                    "the buttons' GPIO chip: a name, path or number (gpiochip0, /dev/gpiochip0, 0)");
  schema.add_string("buttons.up", &s.buttons_up, {}, "the Up button's line: its name on the board, or its offset");
  schema.add_string("buttons.down", &s.buttons_down, {}, "the Down button's line: name or offset");
  schema.add_string("buttons.ok", &s.buttons_ok, {}, "the OK button's line: name or offset");
  schema.add_string("buttons.back", &s.buttons_back, {}, "the Back button's line: name or offset");
  schema.add_bool("buttons.active_low", &s.buttons_active_low,
                  "a press pulls the lines low (switches to ground with pull-ups)");
  schema.add_real("buttons.debounce_ms", &s.buttons_debounce_ms, 0.1, 1000.0,
                  "a level must hold this long after its last edge to count");
  schema.add_real("buttons.long_press_ms", &s.buttons_long_press_ms, 0.0, 60000.0,
                  "Back held this long returns to the top menu (0: off)");
  schema.add_real("buttons.repeat_delay_ms", &s.buttons_repeat_delay_ms, 0.0, 60000.0,
                  "Up/Down held this long start to repeat (0: off)");
  schema.add_real("buttons.repeat_interval_ms", &s.buttons_repeat_interval_ms, 10.0, 60000.0,
                  "Up/Down: one repeat every this long");
}

// [menu], [field], [world], [appliance]: the field flows, the world, the rhythm.
void bind_menu_and_world(ConfigSchema& schema, Settings& s) {
  schema.add_real("menu.countdown_s", &s.menu_countdown_s, 0.0, 60.0,
                  "pointer calibration: seconds to get ready before the pivot collection");
  schema.add_integer("menu.camera_views", &s.menu_camera_views, 3, 100,
                     "camera calibration: views to capture before Solve is offered (the planar solve needs 3)");
  schema.add_integer("field.pivot_poses", &s.field_pivot_poses, 10, 10000,
                     "pointer calibration: distinct poses to collect");
  schema.add_real("field.distinct_deg", &s.field_distinct_deg, 0.1, 45.0,
                  "pointer calibration: a pose is kept when it is this far from every pose kept");
  schema.add_string("field.board", &s.field_board, {},
                    "camera calibration (run): the chessboard's inner corners, COLUMNSxROWS");
  schema.add_real("field.square_m", &s.field_square_m, 0.001, 1.0, "camera calibration (run): the chessboard's square, metres");
  schema.add_string("world.scene", &s.world_scene, {},
                    "the real world the appliance knows (registered real models, virtual objects): a scene file, "
                    "or table, doorway or wall");
  schema.add_string("world.object", &s.world_object, {},
                    "the real object the field registration registers (empty, or one the scene lacks: its first)");
  schema.add_string("world.manipulate", &s.world_manipulate, {},
                    "the virtual object the pointer moves (empty: the scene's first)");
  schema.add_real("appliance.status_interval_s", &s.appliance_status_interval_s, 0.5, 3600.0,
                  "run: a status line (devices, rates, jitter) in the log this often, seconds");
  schema.add_real("appliance.retry_s", &s.appliance_retry_s, 0.05, 60.0,
                  "run: a missing camera or button chip is looked for again this often, seconds");
}

}  // namespace

// In the order `config show` writes them (etc/arkiosk.toml).
void bind_settings(ConfigSchema& schema, Settings& s) {
  bind_general(schema, s);
  bind_camera(schema, s);
  bind_render(schema, s);
  bind_light(schema, s);
  bind_display(schema, s);
  bind_physics(schema, s);
  bind_buttons(schema, s);
  bind_menu_and_world(schema, s);
}

gpio::ButtonsConfig buttons_config(const Settings& s) {
  gpio::ButtonsConfig c;
  const std::string* lines[] = {&s.buttons_up, &s.buttons_down, &s.buttons_ok, &s.buttons_back};
  for (std::size_t i = 0; i < gpio::kButtonCount; ++i) {
    c.lines[i] = {s.buttons_chip, *lines[i], s.buttons_active_low};
    c.timing[i].debounce_ms = s.buttons_debounce_ms;
  }
  for (gpio::Button b : {gpio::Button::up, gpio::Button::down}) {
    c.timing[static_cast<std::size_t>(b)].repeat_delay_ms = s.buttons_repeat_delay_ms;
    c.timing[static_cast<std::size_t>(b)].repeat_interval_ms = s.buttons_repeat_interval_ms;
  }
  c.timing[static_cast<std::size_t>(gpio::Button::back)].long_press_ms = s.buttons_long_press_ms;
  return c;
}

Status validate_settings(const Settings& s, std::string_view source) {
  if (!(s.render_near_m < s.render_far_m)) {
    return fail(Errc::invalid_argument,
                std::string(source) + ": render.near_m = " + std::to_string(s.render_near_m) +
                    " must be less than render.far_m = " + std::to_string(s.render_far_m));
  }
  if (auto bits = depth_bits(s.render_depth_bits); !bits) {
    return fail(Errc::invalid_argument,
                std::string(source) + ": render.depth_bits: " + bits.error().message);
  }
  if (s.gravity_x == 0.0 && s.gravity_y == 0.0 && s.gravity_z == 0.0) {
    return fail(Errc::invalid_argument, std::string(source) + ": gravity.x, gravity.y and gravity.z are all 0: "
                                                              "gravity needs a direction, such as 0, 1, 0 on the screen");
  }
  for (const gpio::ButtonTiming& t : buttons_config(s).timing) {
    if (auto ok = gpio::check_timing(t); !ok) {
      return fail(Errc::invalid_argument, std::string(source) + ": [buttons]: " + ok.error().message);
    }
  }
  return {};
}

const char* scenes_dir() { return ARKIOSK_SCENES_DIR; }

}  // namespace arkiosk::runtime
