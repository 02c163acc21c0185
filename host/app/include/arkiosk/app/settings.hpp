#pragma once
// The appliance's configuration (/etc/arkiosk/arkiosk.toml): the settings struct and
// the schema that validates it. Initial values are the defaults.
#include <string>

#include "arkiosk/core/config.hpp"

namespace arkiosk::app {

struct Settings {
  std::string log_level = "info";
  std::string state_dir = "/var/lib/arkiosk";

  // Nominal camera before calibration: the image size and horizontal field of view.
  int camera_width = 640;
  int camera_height = 480;
  double camera_hfov_deg = 60.0;

  double render_near_m = 0.05;
  double render_far_m = 20.0;
  int render_depth_bits = 24;
};

inline constexpr const char* kDefaultConfigPath = "/etc/arkiosk/arkiosk.toml";

// Binds every key to `settings`; the schema must not outlive it.
void bind_settings(ConfigSchema& schema, Settings& settings);

// Checks that hold across keys (near < far); names both keys.
Status validate_settings(const Settings& settings, std::string_view source);

}  // namespace arkiosk::app
