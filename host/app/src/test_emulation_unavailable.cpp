// The fallback when the binary carries no emulation (a box build, or a library linked
// into a test): weak, so hil/tools/test_emulation.cpp replaces it where it is linked.
#include "arkiosk/app/test_emulation.hpp"

namespace arkiosk::app {

__attribute__((weak)) Result<std::shared_ptr<void>> start_test_emulation(const TestEmulation&) {
  return fail(Errc::not_found,
              "this arkiosk was built without test emulation (it needs umockdev: ARKIOSK_TEST_EMULATION)");
}

}  // namespace arkiosk::app
