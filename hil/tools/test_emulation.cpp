// The test-only emulation inside the arkiosk process (app/test_emulation.hpp): the
// emulated GPIO chip with scripted presses and, optionally, the emulated tracker playing
// a trajectory, on this process's shared umockdev testbed. Linked into `arkiosk` only
// when ARKIOSK_TEST_EMULATION is on; its definition replaces the weak fallback.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cerrno>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "arkiosk/field/field.hpp"
#include "arkiosk/app/test_emulation.hpp"
#include "arkiosk/core/event_log.hpp"
#include "arkiosk/core/log.hpp"
#include "arkiosk/core/time.hpp"
#include "arkiosk/hil/motions.hpp"
#include "arkiosk/hil/tracker_emulator.hpp"
#include "arkiosk/hil/trajectory.hpp"
#include "arkiosk/hil_gpio/gpio_chip_emulator.hpp"

namespace arkiosk::app {
namespace {

struct Emulation {
  std::unique_ptr<hil::TrackerEmulator> tracker;
  std::unique_ptr<hil::GpioChipEmulator> chip;
  // Starts the script once the process has requested all four lines: a press before
  // that would reach no one (the kernel queues events only for a requested line).
  std::thread starter;
  std::atomic<bool> stopping{false};
  ~Emulation() {
    stopping = true;
    if (starter.joinable()) starter.join();
  }
};

struct PressScript {
  std::vector<hil::ScriptedPress> presses;
  std::vector<std::size_t> entry;  // which of the script's entries each press came from (a select gives several)
  bool on_emulator_clock = false;  // "clock": "emulator"; else from the buttons' open
};

Result<PressScript> load_presses(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) return fail(Errc::not_found, path.string() + ": cannot read the button script");
  std::stringstream text;
  text << in.rdbuf();
  const auto j = nlohmann::json::parse(text.str(), nullptr, false);
  if (j.is_discarded() || !j.is_object() || !j.contains("presses") || !j["presses"].is_array()) {
    return fail(Errc::parse, path.string() + ": not a button script: want {\"presses\": [{\"button\": \"ok\", "
                                             "\"at_s\": 1.0, \"hold_ms\": 80, \"bounce_ms\": 5}, ...]}");
  }
  PressScript script;
  for (const auto& [key, value] : j.items()) {
    if (key == "clock" && value.is_string() && (value == "open" || value == "emulator")) {
      script.on_emulator_clock = value == "emulator";
    } else if (key != "presses") {
      return fail(Errc::parse, path.string() + (key == "clock" ? ": clock: 'open' or 'emulator'"
                                                               : ": unknown key '" + key + "' (presses, clock)"));
    }
  }
  static constexpr const char* kButtons[] = {"up", "down", "ok", "back"};
  std::vector<hil::ScriptedPress>& presses = script.presses;
  for (std::size_t i = 0; i < j["presses"].size(); ++i) {
    const auto& p = j["presses"][i];
    const std::string where = fmt::format("{}: presses[{}]", path.string(), i);
    const auto string_at = [&](const char* key) {
      return p.is_object() && p.contains(key) && p[key].is_string() ? p[key].get<std::string>() : std::string();
    };
    // {"select": ITEM}: Down from the top menu's first item to ITEM, then OK, `every_s`
    // apart: the place comes from the menu model (field/field.hpp), so no script copies it.
    const bool select = p.is_object() && p.contains("select");
    std::vector<unsigned> lines;
    if (select) {
      const auto item = enum_named<field::TopItem>(string_at("select"));
      if (!item) return fail(Errc::parse, where + ".select: one of " + choices_text<field::TopItem>());
      lines.assign(static_cast<std::size_t>(place_of(*item)), 1);  // down
      lines.push_back(2);                                           // ok
    } else {
      const auto known = std::find(std::begin(kButtons), std::end(kButtons), string_at("button"));
      if (known == std::end(kButtons)) return fail(Errc::parse, where + ".button: one of up, down, ok, back (or select)");
      lines.push_back(static_cast<unsigned>(known - std::begin(kButtons)));
    }
    for (const auto& [key, value] : p.items()) {
      if (key != (select ? "select" : "button") && key != "at_s" && key != "hold_ms" && key != "bounce_ms" &&
          !(select && key == "every_s")) {
        return fail(Errc::parse, where + ": unknown key '" + key + "' (" +
                                     (select ? "select, at_s, every_s" : "button, at_s") + ", hold_ms, bounce_ms)");
      }
    }
    const auto number = [&](const char* key, double fallback, double most, double& out) {
      const auto& v = p.contains(key) ? p[key] : nlohmann::json(fallback);
      if (!v.is_number() || !(v.get<double>() >= 0) || v.get<double>() > most) return false;
      out = v.get<double>();
      return true;
    };
    hil::ScriptedPress press;
    double at_s = 0, every_s = 0.5;
    if (!number("at_s", -1, 3600, at_s)) return fail(Errc::parse, where + ".at_s: seconds, from 0 to 3600");
    if (!number("every_s", 0.5, 60, every_s) || every_s < 0.1) {
      return fail(Errc::parse, where + ".every_s: seconds, from 0.1 to 60");
    }
    if (!number("hold_ms", 80, 60e3, press.hold_ms) || press.hold_ms <= 0) {
      return fail(Errc::parse, where + ".hold_ms: milliseconds, more than 0 and at most 60000");
    }
    // Real contacts chatter for a few ms; more is a broken switch, and its edges add up.
    if (!number("bounce_ms", 0, 50, press.bounce_ms) || press.bounce_ms >= press.hold_ms) {
      return fail(Errc::parse, where + ".bounce_ms: milliseconds, from 0 to 50 and less than hold_ms");
    }
    for (std::size_t k = 0; k < lines.size(); ++k) {
      press.line = lines[k];
      press.at_ms = 1e3 * (at_s + static_cast<double>(k) * every_s);
      for (const hil::ScriptedPress& earlier : presses) {
        if (earlier.line == press.line && press.at_ms < earlier.at_ms + earlier.hold_ms + earlier.bounce_ms &&
            earlier.at_ms < press.at_ms + press.hold_ms + press.bounce_ms) {
          return fail(Errc::parse, where + ": overlaps an earlier press of the same button");
        }
      }
      presses.push_back(press);
      script.entry.push_back(i);
    }
  }
  return script;
}

// The script as play() takes it, from the moment the buttons opened: on the emulator's
// clock its times move back by how long after its t = 0 that was. Fails naming the first
// press that was due before then (it would reach no one).
Result<std::vector<hil::ScriptedPress>> from_buttons_open(PressScript script, std::optional<TimeNs> script_origin_ns,
                                                          TimeNs opened_ns) {
  if (!script.on_emulator_clock) return std::move(script.presses);
  const double opened_ms = 1e-6 * static_cast<double>(opened_ns - *script_origin_ns);
  for (std::size_t i = 0; i < script.presses.size(); ++i) {
    if (script.presses[i].at_ms < opened_ms) {
      return fail(Errc::timeout, fmt::format("button script: presses[{}] at {:.1f} s on the emulator's clock was "
                                             "due before the buttons opened at {:.1f} s; none is played",
                                             script.entry[i], 1e-3 * script.presses[i].at_ms, 1e-3 * opened_ms));
    }
  }
  for (hil::ScriptedPress& press : script.presses) press.at_ms -= opened_ms;
  return std::move(script.presses);
}

}  // namespace

Result<std::shared_ptr<void>> start_test_emulation(const TestEmulation& emulation) {
  auto e = std::make_shared<Emulation>();
  auto presses = load_presses(emulation.buttons_script);
  if (!presses) return tl::unexpected(presses.error());
  // arkiosk-emulate's t = 0 (its trajectory's and its camera's), when it runs this process.
  std::optional<TimeNs> shared_origin;
  if (const char* env = std::getenv(hil::kTrajectoryOriginEnv)) {
    char* end = nullptr;
    errno = 0;
    const long long ns = std::strtoll(env, &end, 10);
    if (end == env || *end != '\0' || errno == ERANGE || ns <= 0 || ns > monotonic_ns()) {
      return fail(Errc::invalid_argument, fmt::format("{}='{}': expected CLOCK_MONOTONIC nanoseconds, not later than now",
                                                      hil::kTrajectoryOriginEnv, env));
    }
    shared_origin = ns;
  }
  std::optional<TimeNs> script_origin_ns = shared_origin;  // the emulated devices' t = 0
  if (!emulation.tracker_trajectory.empty()) {
    auto trajectory = hil::load_trajectory(emulation.tracker_trajectory);
    if (!trajectory) return tl::unexpected(trajectory.error());
    // The kernel's 64-report hidraw queue (EmulatorOptions' default): when the emulation's
    // socket path stalls, reports are lost as on the box, and the tracker's counters say so.
    hil::EmulatorOptions options;
    // Under arkiosk-emulate, whose camera plays the same trajectory, keep to its t = 0:
    // our device time s is then its time s + (our origin - its origin).
    auto shift_s = std::make_shared<std::atomic<double>>(0.0);
    // Until the tracker below says its own origin:
    if (shared_origin) shift_s->store(ns_to_s(monotonic_ns() - *shared_origin));
    auto tracker = hil::TrackerEmulator::start(
        hil::motion_from([t = std::move(*trajectory), shift_s](double s) { return t.at(s + shift_s->load()); }),
        options);
    if (!tracker) return tl::unexpected(tracker.error());
    if (shared_origin) shift_s->store(ns_to_s((*tracker)->clock_origin_ns() - *shared_origin));
    script_origin_ns = shared_origin.value_or((*tracker)->clock_origin_ns());
    e->tracker = std::move(*tracker);
  }
  if (presses->on_emulator_clock && !script_origin_ns) {
    return fail(Errc::invalid_argument, emulation.buttons_script.string() +
                                            ": clock 'emulator' needs arkiosk-emulate or a tracker trajectory "
                                            "(--test-emulate-tracker)");
  }
  auto chip = hil::GpioChipEmulator::start();
  if (!chip) return tl::unexpected(chip.error());
  e->chip = std::move(*chip);
  e->starter = std::thread([raw = e.get(), script = std::move(*presses), script_origin_ns]() mutable {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (!raw->stopping && raw->chip->counters().requests < 4) {
      if (std::chrono::steady_clock::now() > deadline) return;  // the buttons never opened
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    if (raw->stopping) return;
    auto timed = from_buttons_open(std::move(script), script_origin_ns, monotonic_ns());
    if (!timed) {
      logger("hil")->error("{}", timed.error().message);  // also an error event
      return;
    }
    raw->chip->play(std::move(*timed));
  });
  logger("hil")->warn("TEST EMULATION: buttons from {}{} (never on a real box)", emulation.buttons_script.string(),
                      emulation.tracker_trajectory.empty()
                          ? std::string()
                          : ", tracker playing " + emulation.tracker_trajectory.string());
  emit_event("test_emulation", {{"buttons", emulation.buttons_script.string()},
                                {"tracker", emulation.tracker_trajectory.string()}});
  return std::shared_ptr<void>(e, e.get());
}

}  // namespace arkiosk::app
