// The button driver end to end without the hardware: the real libgpiod (1.6, the v1
// uAPI) and drivers/gpio against the emulated GPIO chip, served by umockdev in this
// process. Run under umockdev-wrapper. Presses are scripted with their contact bounce;
// the events must be what the buttons did, once each.
#include <gtest/gtest.h>

#include <chrono>
#include <mutex>
#include <thread>
#include <vector>

#include "arkiosk/gpio/buttons.hpp"
#include "arkiosk/hil_gpio/gpio_chip_emulator.hpp"

namespace arkiosk {
namespace {

using namespace std::chrono_literals;
using gpio::Action;
using gpio::Button;

struct Recorder {
  std::mutex mutex;
  std::vector<gpio::ButtonEvent> events;
  void operator()(const gpio::ButtonEvent& e) {
    const std::lock_guard lock(mutex);
    events.push_back(e);
  }
  std::vector<gpio::ButtonEvent> take() {
    const std::lock_guard lock(mutex);
    return events;
  }
  // Waits until `n` events have come (or 5 s have passed): a loaded machine may be slow.
  std::vector<gpio::ButtonEvent> wait_for(std::size_t n) {
    const auto deadline = std::chrono::steady_clock::now() + 5s;
    while (std::chrono::steady_clock::now() < deadline) {
      {
        const std::lock_guard lock(mutex);
        if (events.size() >= n) break;
      }
      std::this_thread::sleep_for(5ms);
    }
    std::this_thread::sleep_for(100ms);  // anything more that should not come
    return take();
  }
};

gpio::ButtonsConfig by_name() {
  gpio::ButtonsConfig c;
  const char* names[] = {"BTN_UP", "BTN_DOWN", "BTN_OK", "BTN_BACK"};
  for (std::size_t i = 0; i < gpio::kButtonCount; ++i) c.lines[i] = {"gpiochip0", names[i], true};
  c.timing[std::size_t(Button::down)].repeat_delay_ms = 500;
  c.timing[std::size_t(Button::down)].repeat_interval_ms = 100;
  c.timing[std::size_t(Button::back)].long_press_ms = 1000;
  return c;
}

std::unique_ptr<hil::GpioChipEmulator> chip() {
  auto c = hil::GpioChipEmulator::start();
  EXPECT_TRUE(c) << c.error().message;
  return c ? std::move(*c) : nullptr;
}

int count(const std::vector<gpio::ButtonEvent>& es, Button b, Action a) {
  int n = 0;
  for (const auto& e : es) n += e.button == b && e.action == a;
  return n;
}

TEST(GpioHil, APressWith5msOfBounceIsExactlyOneEventThroughTheRealLibgpiod) {
  auto emulator = chip();
  ASSERT_TRUE(emulator);
  Recorder rec;
  auto buttons = gpio::GpioButtons::open(by_name(), std::ref(rec));
  ASSERT_TRUE(buttons) << buttons.error().message;
  EXPECT_EQ(emulator->counters().requests, 4u);
  const TimeNs before = monotonic_ns();
  emulator->play({{/*line=*/2, /*at_ms=*/10, /*hold_ms=*/150, /*bounce_ms=*/5, /*step=*/0.25}});
  emulator->wait_until_played();
  const auto events = rec.wait_for(2);
  const auto stats = (*buttons)->stats();
  std::printf("%llu level changes (bounce included), %llu edges read, %zu events\n",
              static_cast<unsigned long long>(emulator->counters().edges),
              static_cast<unsigned long long>(stats.edges), events.size());
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[0].button, Button::ok);
  EXPECT_EQ(events[0].action, Action::press);
  EXPECT_EQ(events[1].button, Button::ok);
  EXPECT_EQ(events[1].action, Action::release);
  EXPECT_GE(stats.edges, 20u) << "the bounce did reach the driver";
  // Stamped at the first edge of each bounce (the emulator stamps edges with the
  // script's times): 10 ms after play() and 150 ms apart.
  EXPECT_GE(events[0].t_ns - before, 10'000'000);
  EXPECT_LE(events[0].t_ns - before, 60'000'000) << "play() itself was not that late";
  EXPECT_EQ(events[1].t_ns - events[0].t_ns, 150'000'000);
}

// A worn contact that chatters 30 ms, longer than the debounce time: 121 edges at each
// end, which the driver finds queued (the emulator queues a bounce whole when its last
// edge is due) and reads 16 at a time. Still one press and one release, at the times of
// their first edges.
TEST(GpioHil, ALongBounceFoundQueuedIsStillOnePressAndOneRelease) {
  auto emulator = chip();
  ASSERT_TRUE(emulator);
  Recorder rec;
  auto buttons = gpio::GpioButtons::open(by_name(), std::ref(rec));
  ASSERT_TRUE(buttons) << buttons.error().message;
  emulator->play({{/*line=*/2, /*at_ms=*/10, /*hold_ms=*/200, /*bounce_ms=*/30, /*step=*/0.25}});
  emulator->wait_until_played();
  const auto events = rec.wait_for(2);
  const auto stats = (*buttons)->stats();
  std::printf("%llu edges read, %zu events\n", static_cast<unsigned long long>(stats.edges), events.size());
  EXPECT_GE(stats.edges, 240u) << "the bounce did reach the driver";
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[0].action, Action::press);
  EXPECT_EQ(events[1].action, Action::release);
  EXPECT_EQ(events[1].t_ns - events[0].t_ns, 200'000'000);
}

TEST(GpioHil, ALongPressAndAutoRepeatComeAsConfigured) {
  auto emulator = chip();
  ASSERT_TRUE(emulator);
  Recorder rec;
  auto buttons = gpio::GpioButtons::open(by_name(), std::ref(rec));
  ASSERT_TRUE(buttons) << buttons.error().message;
  emulator->play({{3, 0, 1300, 4}, {1, 0, 1050, 4}});  // Back held 1.3 s; Down held 1.05 s
  emulator->wait_until_played();
  const auto events = rec.wait_for(11);
  EXPECT_EQ(count(events, Button::back, Action::press), 1);
  EXPECT_EQ(count(events, Button::back, Action::long_press), 1);
  EXPECT_EQ(count(events, Button::back, Action::release), 1);
  EXPECT_EQ(count(events, Button::back, Action::repeat), 0) << "Back has no auto-repeat";
  EXPECT_EQ(count(events, Button::down, Action::press), 1);
  EXPECT_EQ(count(events, Button::down, Action::release), 1);
  EXPECT_EQ(count(events, Button::down, Action::long_press), 0) << "Down has no long press";
  // Repeats at 500, 600, ... 1000 ms after the press, each at its due time; a stalled
  // reader skips a missed one rather than bunching them.
  std::vector<TimeNs> repeats;
  TimeNs down_pressed = 0, back_pressed = 0, back_long = 0;
  for (const auto& e : events) {
    if (e.button == Button::down && e.action == Action::repeat) repeats.push_back(e.t_ns);
    if (e.button == Button::down && e.action == Action::press) down_pressed = e.t_ns;
    if (e.button == Button::back && e.action == Action::press) back_pressed = e.t_ns;
    if (e.button == Button::back && e.action == Action::long_press) back_long = e.t_ns;
  }
  std::printf("%zu repeats of Down\n", repeats.size());
  ASSERT_GE(repeats.size(), 3u);
  EXPECT_LE(repeats.size(), 6u);
  for (std::size_t i = 0; i < repeats.size(); ++i) {
    const TimeNs after = repeats[i] - down_pressed;
    EXPECT_GE(after, 500'000'000);
    EXPECT_LE(after, 1'000'000'000);
    EXPECT_EQ((after - 500'000'000) % 100'000'000, 0) << "repeat " << i << " off the 100 ms grid";
    if (i > 0) {
      EXPECT_GT(repeats[i], repeats[i - 1]);
    }
  }
  EXPECT_EQ(back_long - back_pressed, 1000 * 1'000'000);
}

TEST(GpioHil, LinesByOffsetAHeldButtonAtStartAndBadLinesNamed) {
  auto emulator = chip();
  ASSERT_TRUE(emulator);
  emulator->set_level(0, false);  // Up held down before the driver starts
  gpio::ButtonsConfig c = by_name();
  for (std::size_t i = 0; i < gpio::kButtonCount; ++i) c.lines[i].line = std::to_string(i);
  Recorder rec;
  {
    auto buttons = gpio::GpioButtons::open(c, std::ref(rec));
    ASSERT_TRUE(buttons) << buttons.error().message;
    std::this_thread::sleep_for(50ms);
    emulator->set_level(0, true);
    rec.wait_for(1);
  }
  const auto events = rec.take();
  ASSERT_EQ(events.size(), 1u) << "held at start: no press, only its release";
  EXPECT_EQ(events[0].action, Action::release);

  gpio::ButtonsConfig bad = by_name();
  bad.lines[2].line = "BTN_SELECT";
  auto no_line = gpio::GpioButtons::open(bad, {});
  ASSERT_FALSE(no_line);
  EXPECT_NE(no_line.error().message.find("button 'ok'"), std::string::npos) << no_line.error().message;
  EXPECT_NE(no_line.error().message.find("no line named 'BTN_SELECT'"), std::string::npos) << no_line.error().message;
  bad = by_name();
  bad.lines[1].line = "9";
  auto no_offset = gpio::GpioButtons::open(bad, {});
  ASSERT_FALSE(no_offset);
  EXPECT_NE(no_offset.error().message.find("no line 9 (it has lines 0 to 3)"), std::string::npos)
      << no_offset.error().message;
  bad = by_name();
  bad.lines[0].chip = "gpiochip7";
  auto no_chip = gpio::GpioButtons::open(bad, {});
  ASSERT_FALSE(no_chip);
  EXPECT_NE(no_chip.error().message.find("GPIO chip 'gpiochip7'"), std::string::npos) << no_chip.error().message;
}

}  // namespace
}  // namespace arkiosk
