// What this build has, and the factories of the backends it was built without (so the
// app can offer every --display value and say why one cannot work here).
#include "arkiosk/display/display.hpp"

namespace arkiosk::display {

std::vector<std::string_view> backends_built() {
  std::vector<std::string_view> out{"headless"};
#ifdef ARKIOSK_DISPLAY_WITH_GLFW
  out.push_back("window");
#endif
#ifdef ARKIOSK_DISPLAY_WITH_KMS
  out.push_back("kms");
#endif
  return out;
}

#ifndef ARKIOSK_DISPLAY_WITH_GLFW
Result<std::unique_ptr<Display>> open_window(const WindowOptions&) {
  return fail(Errc::not_found, "the window display: arkiosk was built without GLFW support "
                               "(configure with -DARKIOSK_WITH_GLFW=ON and libglfw3-dev)");
}
#endif

#ifndef ARKIOSK_DISPLAY_WITH_KMS
Result<std::unique_ptr<Display>> open_kms(const KmsOptions&) {
  return fail(Errc::not_found, "the KMS display: arkiosk was built without KMS support "
                               "(configure with -DARKIOSK_WITH_KMS=ON and libgbm-dev, libdrm-dev)");
}
#endif

}  // namespace arkiosk::display
