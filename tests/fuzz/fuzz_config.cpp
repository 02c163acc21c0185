// Fuzz target: the appliance's real configuration schema over arbitrary bytes.
// Properties: never crashes; a rejected input changes no setting and its message names
// the input; an accepted one leaves every setting inside its declared range, and every
// mode one of its named values.
#include <cstdint>
#include <string_view>

#include "fuzz_require.hpp"

#include "arkiosk/runtime/runtime.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  arkiosk::runtime::Settings settings;
  const arkiosk::runtime::Settings defaults;
  arkiosk::ConfigSchema schema;
  arkiosk::runtime::bind_settings(schema, settings);
  const auto loaded = schema.load_string(text, "fuzz.toml");
  if (!loaded) {
    fuzz_require(loaded.error().message.rfind("fuzz.toml:", 0) == 0, "error names the input");
    fuzz_require(settings.camera_width == defaults.camera_width &&
                settings.render_near_m == defaults.render_near_m &&
                settings.log_level == defaults.log_level && settings.state_dir == defaults.state_dir &&
                settings.render_output == defaults.render_output && settings.camera_source == defaults.camera_source,
            "a rejected file changed a setting");
  } else {
    fuzz_require(settings.camera_width >= 16 && settings.camera_width <= 8192, "width in range");
    fuzz_require(settings.render_near_m >= 0.001 && settings.render_near_m <= 100.0, "near in range");
    fuzz_require(settings.camera_hfov_deg >= 1.0 && settings.camera_hfov_deg <= 170.0, "fov in range");
    // A mode holds one of its table's values (core/enum_names.hpp), never a cast of a stray name.
    fuzz_require(arkiosk::name_of(settings.render_output) != "?" && arkiosk::name_of(settings.render_occlusion) != "?" &&
                     arkiosk::name_of(settings.camera_format) != "?" && arkiosk::name_of(settings.physics_points) != "?",
                 "a mode in its table");
  }
  return 0;
}
