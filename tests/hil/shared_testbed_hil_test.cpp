// The emulated tracker and the emulated GPIO chip in one process, on the one shared
// umockdev testbed (hil/umockdev), as a field-calibration test needs them: the real
// hidapi and TrackerStream read reports while the real libgpiod and GpioButtons read
// scripted presses, the tracker is unplugged and replugged under the buttons, and either
// emulator stops (and starts again) while the other goes on. Run under umockdev-wrapper.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

#include "arkiosk/gpio/buttons.hpp"
#include "arkiosk/hil/motions.hpp"
#include "arkiosk/hil/tracker_emulator.hpp"
#include "arkiosk/hil_gpio/gpio_chip_emulator.hpp"
#include "arkiosk/tracker/hid_tracker.hpp"
#include "arkiosk/tracker/stream.hpp"

namespace arkiosk {
namespace {

using namespace std::chrono_literals;
using gpio::Action;
using gpio::Button;

template <class Predicate>
bool wait_for(Predicate done, std::chrono::milliseconds limit) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  while (!done()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(1ms);
  }
  return true;
}

struct Recorder {
  std::mutex mutex;
  std::vector<gpio::ButtonEvent> events;
  void operator()(const gpio::ButtonEvent& e) {
    const std::lock_guard lock(mutex);
    events.push_back(e);
  }
  // Waits until `n` events have come (or 5 s have passed), then a little longer for any
  // that should not come; hands them over and starts afresh.
  std::vector<gpio::ButtonEvent> take(std::size_t n) {
    wait_for([&] {
      const std::lock_guard lock(mutex);
      return events.size() >= n;
    }, 5000ms);
    std::this_thread::sleep_for(100ms);
    const std::lock_guard lock(mutex);
    return std::exchange(events, {});
  }
};

gpio::ButtonsConfig by_name() {
  gpio::ButtonsConfig c;
  const char* names[] = {"BTN_UP", "BTN_DOWN", "BTN_OK", "BTN_BACK"};
  for (std::size_t i = 0; i < gpio::kButtonCount; ++i) c.lines[i] = {"gpiochip0", names[i], true};
  return c;
}

tracker::StreamOptions at_1khz() {
  tracker::StreamOptions options;
  options.rate_hz = 1000;
  return options;
}

std::unique_ptr<hil::TrackerEmulator> start_tracker() {
  // The kernel's own 64-report hidraw queue (EmulatorOptions' default): a stall of the
  // reader loses reports, and every one lost must be one the queue dropped.
  auto t = hil::TrackerEmulator::start(hil::motion_from(hil::pivot_demo));
  EXPECT_TRUE(t) << t.error().message;
  return t ? std::move(*t) : nullptr;
}

std::unique_ptr<hil::GpioChipEmulator> start_chip() {
  auto c = hil::GpioChipEmulator::start();
  EXPECT_TRUE(c) << c.error().message;
  return c ? std::move(*c) : nullptr;
}

// The field's press: 150 ms with 5 ms of contact bounce, which must come as exactly one
// press and one release of `button`.
void expect_one_press(hil::GpioChipEmulator& chip, gpio::GpioButtons& buttons, Recorder& rec, Button button) {
  const auto edges_before = buttons.stats().edges;
  chip.play({{static_cast<unsigned>(button), /*at_ms=*/10, /*hold_ms=*/150, /*bounce_ms=*/5, /*step=*/0.25}});
  chip.wait_until_played();
  const auto events = rec.take(2);
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[0].button, button);
  EXPECT_EQ(events[0].action, Action::press);
  EXPECT_EQ(events[1].button, button);
  EXPECT_EQ(events[1].action, Action::release);
  EXPECT_EQ(events[1].t_ns - events[0].t_ns, 150'000'000);
  EXPECT_GE(buttons.stats().edges - edges_before, 20u) << "the bounce did reach the driver";
}

// The tracker streams: `more` reports after now, within 2 s.
void expect_streaming(const tracker::TrackerStream& stream, std::uint64_t more = 100) {
  const auto before = stream.stats().reports;
  ASSERT_TRUE(wait_for([&] { return stream.stats().reports >= before + more; }, 2000ms)) << stream.stats().status;
}

// Both at once: reports keep coming while a press is read.
void expect_both_working(hil::GpioChipEmulator& chip, gpio::GpioButtons& buttons, Recorder& rec,
                         const tracker::TrackerStream& stream, Button button) {
  const auto reports_before = stream.stats().reports;
  ASSERT_NO_FATAL_FAILURE(expect_one_press(chip, buttons, rec, button));
  EXPECT_GT(stream.stats().reports, reports_before) << "no tracker report during the press";
  ASSERT_NO_FATAL_FAILURE(expect_streaming(stream));
  EXPECT_TRUE(stream.stats().connected);
}

void run_together(bool tracker_first) {
  std::unique_ptr<hil::TrackerEmulator> tracker;
  std::unique_ptr<hil::GpioChipEmulator> chip;
  if (tracker_first) {
    tracker = start_tracker();
    chip = start_chip();
  } else {
    chip = start_chip();
    tracker = start_tracker();
  }
  ASSERT_TRUE(tracker);
  ASSERT_TRUE(chip);
  EXPECT_EQ(tracker->root_dir(), chip->root_dir()) << "one testbed for both";

  // The drivers are declared after the emulators: each goes before its emulator does.
  Recorder rec;
  auto buttons = gpio::GpioButtons::open(by_name(), std::ref(rec));
  ASSERT_TRUE(buttons) << buttons.error().message;
  auto stream = std::make_unique<tracker::TrackerStream>(at_1khz());
  ASSERT_NO_FATAL_FAILURE(expect_streaming(*stream, 200));
  ASSERT_NO_FATAL_FAILURE(expect_both_working(*chip, **buttons, rec, *stream, Button::ok));
  {
    // Read in this order: a report the stream saw lost was dropped before, so lost can
    // only trail the emulated kernel's overflow count while reports still flow.
    const auto lost = stream->stats().lost;
    EXPECT_LE(lost, tracker->counters().overflowed) << "every report lost was one the queue dropped";
  }

  // The tracker goes and comes back; the buttons do not notice.
  tracker->unplug();
  ASSERT_TRUE(wait_for([&] { return !stream->stats().connected; }, 500ms)) << "the unplug was not noticed";
  ASSERT_NO_FATAL_FAILURE(expect_one_press(*chip, **buttons, rec, Button::up));
  tracker->replug();
  ASSERT_NO_FATAL_FAILURE(expect_streaming(*stream));
  EXPECT_EQ(stream->stats().connects, 2u);
  ASSERT_NO_FATAL_FAILURE(expect_both_working(*chip, **buttons, rec, *stream, Button::down));

  // The first one started stops (it created the testbed); the other goes on, and the
  // stopped one starts again beside it.
  const std::string root = chip->root_dir();
  if (tracker_first) {
    stream.reset();
    tracker.reset();
    EXPECT_FALSE(std::filesystem::exists(root + "/dev/hidraw0")) << "the stopped tracker left its node";
    EXPECT_TRUE(std::filesystem::exists(root + "/dev/gpiochip0")) << "the tracker's stop took the chip's node";
    const auto found = tracker::list_trackers();
    ASSERT_TRUE(found) << found.error().message;
    EXPECT_TRUE(found->empty()) << "the stopped tracker is still enumerated";
    ASSERT_NO_FATAL_FAILURE(expect_one_press(*chip, **buttons, rec, Button::back));
    tracker = start_tracker();
    ASSERT_TRUE(tracker);
    stream = std::make_unique<tracker::TrackerStream>(at_1khz());
    ASSERT_NO_FATAL_FAILURE(expect_streaming(*stream, 200));
  } else {
    buttons->reset();
    chip.reset();
    EXPECT_FALSE(std::filesystem::exists(root + "/dev/gpiochip0")) << "the stopped chip left its node";
    EXPECT_TRUE(std::filesystem::exists(root + "/dev/hidraw0")) << "the chip's stop took the tracker's node";
    ASSERT_NO_FATAL_FAILURE(expect_streaming(*stream));
    EXPECT_EQ(stream->stats().connects, 2u) << "the chip's stop disturbed the tracker";
    chip = start_chip();
    ASSERT_TRUE(chip);
    buttons = gpio::GpioButtons::open(by_name(), std::ref(rec));
    ASSERT_TRUE(buttons) << buttons.error().message;
  }
  ASSERT_NO_FATAL_FAILURE(expect_both_working(*chip, **buttons, rec, *stream, Button::ok));
  EXPECT_EQ(tracker->root_dir(), chip->root_dir());
  stream.reset();
  buttons->reset();
}

TEST(SharedTestbedHil, TrackerThenGpioChipRunTogetherThroughUnplugReplugAndAStop) { run_together(true); }

TEST(SharedTestbedHil, GpioChipThenTrackerRunTogetherThroughUnplugReplugAndAStop) { run_together(false); }

// One process holds one testbed, so a second device of the same name cannot join it; it
// is refused with a reason, and the first one goes on.
TEST(SharedTestbedHil, ASecondTrackerIsRefusedAndTheFirstGoesOn) {
  auto first = start_tracker();
  ASSERT_TRUE(first);
  const auto second = hil::TrackerEmulator::start(hil::motion_from(hil::pivot_demo));
  ASSERT_FALSE(second);
  EXPECT_NE(second.error().message.find("/dev/hidraw0 is served already by another emulated device"),
            std::string::npos)
      << second.error().message;
  tracker::TrackerStream stream(at_1khz());
  ASSERT_NO_FATAL_FAILURE(expect_streaming(stream, 200));
}

TEST(SharedTestbedHil, ASecondChipOfTheSameNameIsRefusedAndTheFirstGoesOn) {
  auto chip = start_chip();
  ASSERT_TRUE(chip);
  const auto second = hil::GpioChipEmulator::start();
  ASSERT_FALSE(second);
  EXPECT_NE(second.error().message.find("another emulated device in this process"), std::string::npos)
      << second.error().message;
  Recorder rec;
  auto buttons = gpio::GpioButtons::open(by_name(), std::ref(rec));
  ASSERT_TRUE(buttons) << buttons.error().message;
  ASSERT_NO_FATAL_FAILURE(expect_one_press(*chip, **buttons, rec, Button::ok));
  buttons->reset();
}

}  // namespace
}  // namespace arkiosk
