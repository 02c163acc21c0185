#include "arkiosk/app/settings.hpp"

#include <iterator>
#include <string>
#include <vector>

#include "arkiosk/core/depth.hpp"
#include "arkiosk/core/log.hpp"

namespace arkiosk::app {

void bind_settings(ConfigSchema& schema, Settings& s) {
  schema.add_string("log.level", &s.log_level,
                    std::vector<std::string>(std::begin(kLogLevels), std::end(kLogLevels)),
                    "level of every module's logger");
  schema.add_string("state.dir", &s.state_dir, {},
                    "directory of the calibration state: versioned JSON, written atomically");
  schema.add_integer("camera.width", &s.camera_width, 16, 8192, "camera image width in pixels");
  schema.add_integer("camera.height", &s.camera_height, 16, 8192,
                     "camera image height in pixels");
  schema.add_real("camera.hfov_deg", &s.camera_hfov_deg, 1.0, 170.0,
                  "nominal horizontal field of view before calibration, degrees");
  schema.add_real("render.near_m", &s.render_near_m, 0.001, 100.0, "near clip plane, metres");
  schema.add_real("render.far_m", &s.render_far_m, 0.01, 10000.0, "far clip plane, metres");
  schema.add_integer("render.depth_bits", &s.render_depth_bits, 16, 32,
                     "depth-buffer precision in bits: 16, 24 or 32");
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
  return {};
}

}  // namespace arkiosk::app
