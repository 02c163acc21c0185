// The button debouncer against scripted contact behaviour: bounce of a few
// milliseconds gives exactly one press and one release, stamped at the first edge; a
// glitch shorter than the debounce time gives nothing; a long press and auto-repeat come
// at the configured times; a late caller gets no burst of repeats.
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "arkiosk/gpio/buttons.hpp"

namespace arkiosk::gpio {
namespace {

constexpr TimeNs kMs = 1'000'000;
constexpr TimeNs kT0 = 1'000'000 * kMs;  // some monotonic time

struct Edge {
  TimeNs t;
  bool pressed;
};

// Contact bounce: the level flips every `step_us` for `span_ms`, ending at `final`.
std::vector<Edge> bounce(TimeNs start, bool final, double span_ms, int step_us) {
  std::vector<Edge> edges;
  bool level = final;
  const TimeNs span = static_cast<TimeNs>(span_ms * kMs);
  int i = 0;
  for (TimeNs t = start; t < start + span; t += step_us * 1000, ++i) {
    edges.push_back({t, level});
    level = !level;
  }
  edges.push_back({start + span, final});
  return edges;
}

// Feeds the edges in time order and polls every millisecond up to `until`, as the
// reader thread would (it also wakes at next_deadline, which a 1 ms poll covers).
std::vector<Debouncer::Transition> run(Debouncer& d, const std::vector<Edge>& edges, TimeNs until) {
  std::vector<Debouncer::Transition> out;
  std::size_t next = 0;
  for (TimeNs now = kT0; now <= until; now += kMs) {
    while (next < edges.size() && edges[next].t <= now) {
      d.edge(edges[next].t, edges[next].pressed);
      ++next;
    }
    Debouncer::Transition got[3];
    const std::size_t n = d.advance(now, got);
    out.insert(out.end(), got, got + n);
  }
  return out;
}

int count(const std::vector<Debouncer::Transition>& ts, Action a) {
  int n = 0;
  for (const auto& t : ts) n += t.action == a;
  return n;
}

TEST(Debounce, APressWith5msOfBounceIsOneEventAndSoIsItsRelease) {
  for (int step_us : {100, 300, 700}) {
    SCOPED_TRACE(step_us);
    ButtonTiming timing;
    timing.debounce_ms = 20;
    Debouncer d(timing);
    auto edges = bounce(kT0 + 10 * kMs, true, 5.0, step_us);
    const auto release = bounce(kT0 + 300 * kMs, false, 5.0, step_us);
    edges.insert(edges.end(), release.begin(), release.end());
    const auto ts = run(d, edges, kT0 + 600 * kMs);
    ASSERT_EQ(ts.size(), 2u);
    EXPECT_EQ(ts[0].action, Action::press);
    EXPECT_EQ(ts[0].t_ns, kT0 + 10 * kMs) << "stamped at the first edge of the bounce";
    EXPECT_EQ(ts[1].action, Action::release);
    EXPECT_EQ(ts[1].t_ns, kT0 + 300 * kMs);
    EXPECT_FALSE(d.pressed());
  }
}

TEST(Debounce, AGlitchShorterThanTheDebounceTimeIsNothing) {
  Debouncer d;  // 20 ms
  const std::vector<Edge> glitch{{kT0 + 10 * kMs, true}, {kT0 + 25 * kMs, false}};
  EXPECT_TRUE(run(d, glitch, kT0 + 200 * kMs).empty());
  // A press held just past the debounce time counts.
  Debouncer e;
  const std::vector<Edge> press{{kT0 + 10 * kMs, true}};
  const auto ts = run(e, press, kT0 + 31 * kMs);
  ASSERT_EQ(ts.size(), 1u);
  EXPECT_EQ(ts[0].action, Action::press);
}

TEST(Debounce, ALongPressComesOnceAtItsTime) {
  ButtonTiming timing;
  timing.long_press_ms = 1000;
  Debouncer d(timing);
  std::vector<Edge> edges = bounce(kT0 + 5 * kMs, true, 3.0, 250);
  const auto release = bounce(kT0 + 1805 * kMs, false, 3.0, 250);
  edges.insert(edges.end(), release.begin(), release.end());
  const auto ts = run(d, edges, kT0 + 2000 * kMs);
  ASSERT_EQ(ts.size(), 3u);
  EXPECT_EQ(ts[0].action, Action::press);
  EXPECT_EQ(ts[1].action, Action::long_press);
  EXPECT_EQ(ts[1].t_ns, kT0 + 1005 * kMs);
  EXPECT_EQ(ts[2].action, Action::release);
  // A short press gives no long press.
  Debouncer s(timing);
  EXPECT_EQ(count(run(s, {{kT0, true}, {kT0 + 400 * kMs, false}}, kT0 + 2000 * kMs), Action::long_press), 0);
}

TEST(Debounce, AutoRepeatStartsAfterTheDelayAndKeepsTheInterval) {
  ButtonTiming timing;
  timing.repeat_delay_ms = 500;
  timing.repeat_interval_ms = 100;
  Debouncer d(timing);
  const auto ts = run(d, {{kT0 + 10 * kMs, true}, {kT0 + 1060 * kMs, false}}, kT0 + 1200 * kMs);
  ASSERT_EQ(count(ts, Action::repeat), 6);  // at 510, 610, ..., 1010 ms
  std::vector<TimeNs> at;
  for (const auto& t : ts)
    if (t.action == Action::repeat) at.push_back(t.t_ns - kT0);
  for (std::size_t i = 0; i < at.size(); ++i) EXPECT_EQ(at[i], (510 + 100 * static_cast<TimeNs>(i)) * kMs);
  EXPECT_EQ(ts.back().action, Action::release);
}

TEST(Debounce, ALateCallerGetsOneRepeatNotABurstAndDeadlinesSayWhenToCome) {
  ButtonTiming timing;
  timing.repeat_delay_ms = 500;
  timing.repeat_interval_ms = 100;
  Debouncer d(timing);
  EXPECT_EQ(d.next_deadline(), Debouncer::kNever);
  d.edge(kT0, true);
  EXPECT_EQ(d.next_deadline(), kT0 + 20 * kMs);
  Debouncer::Transition got[3];
  ASSERT_EQ(d.advance(kT0 + 20 * kMs, got), 1u);
  EXPECT_EQ(d.next_deadline(), kT0 + 500 * kMs);
  ASSERT_EQ(d.advance(kT0 + 1234 * kMs, got), 1u);  // seven repeats were due
  EXPECT_EQ(got[0].action, Action::repeat);
  EXPECT_EQ(d.next_deadline(), kT0 + 1300 * kMs);
}

TEST(Debounce, HeldAtStartIsNeitherAPressNorALongPress) {
  ButtonTiming timing;
  timing.long_press_ms = 500;
  Debouncer d(timing, /*pressed_at_start=*/true);
  const auto ts = run(d, {{kT0 + 2000 * kMs, false}}, kT0 + 2100 * kMs);
  ASSERT_EQ(ts.size(), 1u);
  EXPECT_EQ(ts[0].action, Action::release);
}

// Edges read late come in a batch; advancing to each edge's time before feeding it (as
// GpioButtons does) keeps a quick tap whose press and release arrive together.
TEST(Debounce, ATapReadInOneBatchIsStillAPressAndARelease) {
  Debouncer d;
  Debouncer::Transition got[3];
  std::vector<Debouncer::Transition> ts;
  for (const Edge& e : std::vector<Edge>{{kT0, true}, {kT0 + 60 * kMs, false}}) {
    const std::size_t n = d.advance(e.t, got);
    ts.insert(ts.end(), got, got + n);
    d.edge(e.t, e.pressed);
  }
  const std::size_t n = d.advance(kT0 + 300 * kMs, got);
  ts.insert(ts.end(), got, got + n);
  ASSERT_EQ(ts.size(), 2u);
  EXPECT_EQ(ts[0].action, Action::press);
  EXPECT_EQ(ts[0].t_ns, kT0);
  EXPECT_EQ(ts[1].action, Action::release);
  EXPECT_EQ(ts[1].t_ns, kT0 + 60 * kMs);
}

// A line that glitches every 10 ms (never quiet for a debounce time) and then is really
// pressed: the press is stamped near its own start, not at the first glitch, so a long
// press does not fire the moment it settles.
TEST(Debounce, ARunOfGlitchesDoesNotPullAPressesTimeBack) {
  ButtonTiming timing;
  timing.long_press_ms = 1000;
  Debouncer d(timing);
  std::vector<Edge> edges;
  for (int i = 0; i < 20; ++i) {
    edges.push_back({kT0 + i * 10 * kMs, true});
    edges.push_back({kT0 + i * 10 * kMs + kMs, false});
  }
  const TimeNs press = kT0 + 205 * kMs;
  edges.push_back({press, true});
  const auto ts = run(d, edges, press + 500 * kMs);
  ASSERT_EQ(ts.size(), 1u) << "a press and no long press half a second in";
  EXPECT_EQ(ts[0].action, Action::press);
  EXPECT_LE(press - ts[0].t_ns, 40 * kMs) << "stamped at most two debounce times before the press";
}

TEST(Debounce, BadTimingsAreNamed) {
  ButtonTiming t;
  EXPECT_TRUE(check_timing(t));
  t.debounce_ms = 0;
  EXPECT_NE(check_timing(t).error().message.find("debounce_ms"), std::string::npos);
  t = {};
  t.long_press_ms = 10;  // shorter than the debounce
  EXPECT_NE(check_timing(t).error().message.find("long_press_ms"), std::string::npos);
  t = {};
  t.repeat_delay_ms = 300;
  t.repeat_interval_ms = 1;
  EXPECT_NE(check_timing(t).error().message.find("repeat_interval_ms"), std::string::npos);
  t = {};
  t.debounce_ms = NAN;
  EXPECT_FALSE(check_timing(t));
  t = {};
  t.long_press_ms = 1e13;  // would overflow nanoseconds
  EXPECT_NE(check_timing(t).error().message.find("at most 60000"), std::string::npos);
}

}  // namespace
}  // namespace arkiosk::gpio
