// Fuzz target: the trajectory parser over arbitrary bytes. Properties: never crashes
// or throws; an accepted trajectory evaluates to rigid poses; a rejected one says why.
#include <cstdint>
#include <string_view>

#include "fuzz_require.hpp"

#include "arkiosk/hil/trajectory.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const auto t = arkiosk::hil::parse_trajectory(text, "fuzz.json");
  if (t) {
    for (double s : {-1.0, 0.0, 0.5, 3.0, 100.0}) {
      const auto p = t->at(s);
      fuzz_require(arkiosk::is_rotation(p.camera.linear(), 1e-9) &&
                       arkiosk::is_rotation(p.object.linear(), 1e-9) &&
                       arkiosk::is_rotation(p.pointer.linear(), 1e-9),
                   "every pose is rigid");
    }
  } else {
    fuzz_require(t.error().message.rfind("fuzz.json", 0) == 0, "error names the input");
  }
  return 0;
}
