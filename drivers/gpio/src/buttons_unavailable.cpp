// GpioButtons in a build without libgpiod: opening says so.
#include "arkiosk/gpio/buttons.hpp"

namespace arkiosk::gpio {

struct GpioButtons::Impl {};

Result<std::unique_ptr<GpioButtons>> GpioButtons::open(const ButtonsConfig&, Listener) {
  return fail(Errc::not_found,
              "buttons: built without libgpiod support (install libgpiod-dev, configure with -DARKIOSK_WITH_GPIOD=ON)");
}
GpioButtons::GpioButtons(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
GpioButtons::~GpioButtons() = default;
void GpioButtons::stop() {}
ButtonsStats GpioButtons::stats() const { return {}; }
std::string library_version() { return {}; }

}  // namespace arkiosk::gpio
