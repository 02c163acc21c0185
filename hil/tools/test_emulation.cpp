// The test-only emulation inside the arkiosk process (app/test_emulation.hpp): the
// emulated GPIO chip with scripted presses and, optionally, the emulated tracker playing
// a trajectory, on this process's shared umockdev testbed. Linked into `arkiosk` only
// when ARKIOSK_TEST_EMULATION is on; its definition replaces the weak fallback.
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "arkiosk/app/test_emulation.hpp"
#include "arkiosk/core/log.hpp"
#include "arkiosk/hil/motions.hpp"
#include "arkiosk/hil/tracker_emulator.hpp"
#include "arkiosk/hil/trajectory.hpp"
#include "arkiosk/hil_gpio/gpio_chip_emulator.hpp"

namespace arkiosk::app {
namespace {

struct Emulation {
  std::unique_ptr<hil::TrackerEmulator> tracker;
  std::unique_ptr<hil::GpioChipEmulator> chip;
};

Result<std::vector<hil::ScriptedPress>> load_presses(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) return fail(Errc::not_found, path.string() + ": cannot read the button script");
  std::stringstream text;
  text << in.rdbuf();
  const auto j = nlohmann::json::parse(text.str(), nullptr, false);
  if (j.is_discarded() || !j.is_object() || !j.contains("presses") || !j["presses"].is_array()) {
    return fail(Errc::parse, path.string() + ": not a button script: want {\"presses\": [{\"button\": \"ok\", "
                                             "\"at_s\": 1.0, \"hold_ms\": 80, \"bounce_ms\": 5}, ...]}");
  }
  static constexpr const char* kButtons[] = {"up", "down", "ok", "back"};
  std::vector<hil::ScriptedPress> presses;
  for (std::size_t i = 0; i < j["presses"].size(); ++i) {
    const auto& p = j["presses"][i];
    const std::string where = fmt::format("{}: presses[{}]", path.string(), i);
    const std::string button = p.is_object() && p.contains("button") && p["button"].is_string() ? p["button"].get<std::string>() : "";
    const auto known = std::find(std::begin(kButtons), std::end(kButtons), button);
    if (known == std::end(kButtons)) return fail(Errc::parse, where + ".button: one of up, down, ok, back");
    hil::ScriptedPress press;
    press.line = static_cast<unsigned>(known - std::begin(kButtons));
    const auto number = [&](const char* key, double fallback, double& out) {
      const auto& v = p.contains(key) ? p[key] : nlohmann::json(fallback);
      if (!v.is_number() || !(v.get<double>() >= 0) || v.get<double>() > 3600e3) return false;
      out = v.get<double>();
      return true;
    };
    double at_s = 0;
    if (!number("at_s", -1, at_s)) return fail(Errc::parse, where + ".at_s: seconds from the start, 0 or more");
    if (!number("hold_ms", 80, press.hold_ms) || press.hold_ms <= 0) {
      return fail(Errc::parse, where + ".hold_ms: a positive number of milliseconds");
    }
    if (!number("bounce_ms", 0, press.bounce_ms)) return fail(Errc::parse, where + ".bounce_ms: 0 or more ms");
    press.at_ms = 1e3 * at_s;
    presses.push_back(press);
  }
  return presses;
}

}  // namespace

Result<std::shared_ptr<void>> start_test_emulation(const TestEmulation& emulation) {
  auto e = std::make_shared<Emulation>();
  auto presses = load_presses(emulation.buttons_script);
  if (!presses) return tl::unexpected(presses.error());
  if (!emulation.tracker_trajectory.empty()) {
    auto trajectory = hil::load_trajectory(emulation.tracker_trajectory);
    if (!trajectory) return tl::unexpected(trajectory.error());
    hil::EmulatorOptions options;
    options.queue_reports = 5000;  // the emulation's socket path stalls at times (EmulatorOptions)
    auto tracker = hil::TrackerEmulator::start(
        hil::motion_from([t = std::move(*trajectory)](double s) { return t.at(s); }), options);
    if (!tracker) return tl::unexpected(tracker.error());
    e->tracker = std::move(*tracker);
  }
  auto chip = hil::GpioChipEmulator::start();
  if (!chip) return tl::unexpected(chip.error());
  e->chip = std::move(*chip);
  e->chip->play(std::move(*presses));
  logger("hil")->warn("TEST EMULATION: buttons from {}{} (never on a real box)", emulation.buttons_script.string(),
                      emulation.tracker_trajectory.empty()
                          ? std::string()
                          : ", tracker playing " + emulation.tracker_trajectory.string());
  return std::shared_ptr<void>(e, e.get());
}

}  // namespace arkiosk::app
