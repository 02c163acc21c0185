// Fuzz target: the target camera's view script (hil_camera/target_views.hpp) over
// arbitrary bytes. Properties: never crashes or throws; an accepted script's views are
// in time order and every board pose is rigid and in front of the camera; a rejected
// one says why, naming the input.
#include <cstdint>
#include <string_view>

#include "fuzz_require.hpp"

#include "arkiosk/hil_camera/target_views.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const auto views = arkiosk::hil::parse_target_views(text, "fuzz.json");
  if (views) {
    double last = -1;
    for (const auto& v : views->views) {
      fuzz_require(v.from_s > last, "views in time order");
      last = v.from_s;
      if (v.T_camera_target) {
        fuzz_require(arkiosk::is_rotation(v.T_camera_target->linear(), 1e-9), "every pose is rigid");
        fuzz_require(v.T_camera_target->translation().z() > 0, "the board is in front");
      }
    }
    (void)views->at(-1.0);
    (void)views->at(1e9);
  } else {
    fuzz_require(views.error().message.rfind("fuzz.json", 0) == 0, "error names the input");
  }
  return 0;
}
