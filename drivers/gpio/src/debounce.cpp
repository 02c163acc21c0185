#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "arkiosk/gpio/buttons.hpp"

namespace arkiosk::gpio {

std::string_view to_string(Button button) {
  switch (button) {
    case Button::up: return "up";
    case Button::down: return "down";
    case Button::ok: return "ok";
    case Button::back: return "back";
  }
  return "?";
}

std::string_view to_string(Action action) {
  switch (action) {
    case Action::press: return "press";
    case Action::release: return "release";
    case Action::long_press: return "long_press";
    case Action::repeat: return "repeat";
  }
  return "?";
}

Status check_timing(const ButtonTiming& t) {
  const auto bad = [](const char* field, double value, const char* allowed) {
    return fail(Errc::invalid_argument,
                std::string("button timing: ") + field + " = " + std::to_string(value) + " ms; " + allowed);
  };
  if (!std::isfinite(t.debounce_ms) || !(t.debounce_ms > 0.0) || t.debounce_ms > 1000.0)
    return bad("debounce_ms", t.debounce_ms, "it must be more than 0 and at most 1000");
  if (!std::isfinite(t.long_press_ms) || (t.long_press_ms != 0.0 && !(t.long_press_ms > t.debounce_ms)))
    return bad("long_press_ms", t.long_press_ms, "it must be 0 (none) or longer than the debounce time");
  if (!std::isfinite(t.repeat_delay_ms) || (t.repeat_delay_ms != 0.0 && !(t.repeat_delay_ms > t.debounce_ms)))
    return bad("repeat_delay_ms", t.repeat_delay_ms, "it must be 0 (none) or longer than the debounce time");
  if (!std::isfinite(t.repeat_interval_ms) || !(t.repeat_interval_ms >= 10.0))
    return bad("repeat_interval_ms", t.repeat_interval_ms, "it must be at least 10");
  for (const auto& [field, value] : {std::pair{"long_press_ms", t.long_press_ms}, {"repeat_delay_ms", t.repeat_delay_ms},
                                     {"repeat_interval_ms", t.repeat_interval_ms}}) {
    if (value > 60'000.0) return bad(field, value, "it must be at most 60000 (a minute)");
  }
  return {};
}

namespace {
TimeNs ms_to_ns(double ms) { return static_cast<TimeNs>(std::llround(ms * 1e6)); }
}  // namespace

Debouncer::Debouncer(const ButtonTiming& t, bool pressed_at_start)
    : debounce_ns_(ms_to_ns(t.debounce_ms)), long_ns_(ms_to_ns(t.long_press_ms)), delay_ns_(ms_to_ns(t.repeat_delay_ms)),
      interval_ns_(ms_to_ns(t.repeat_interval_ms)), raw_(pressed_at_start), stable_(pressed_at_start),
      last_edge_(std::numeric_limits<TimeNs>::min() / 2) {
  // Held at start: no press was seen, so it neither long-presses nor repeats until the
  // next press.
  long_sent_ = true;
}

void Debouncer::edge(TimeNs t, bool pressed) {
  if (pressed == raw_) return;
  if (t < last_edge_) t = last_edge_;
  // Leaving the stable level after it held a debounce time: a new burst begins (bounce
  // inside a burst keeps its first edge as the event's time). A line that glitches
  // again and again never rests that long, so a burst is also at most two debounce
  // times old: a real press after a run of glitches is stamped near its own start.
  if (raw_ == stable_ && (t - last_edge_ >= debounce_ns_ || t - burst_start_ > 2 * debounce_ns_)) burst_start_ = t;
  raw_ = pressed;
  last_edge_ = t;
}

std::size_t Debouncer::advance(TimeNs now, std::span<Transition> out) {
  std::size_t n = 0;
  const auto emit = [&](Action a, TimeNs t) {
    if (n < out.size()) out[n++] = {a, t};
  };
  if (raw_ != stable_ && now - last_edge_ >= debounce_ns_) {
    stable_ = raw_;
    emit(stable_ ? Action::press : Action::release, burst_start_);
    if (stable_) {
      pressed_at_ = burst_start_;
      long_sent_ = long_ns_ == 0;
      next_repeat_ = delay_ns_ == 0 ? kNever : pressed_at_ + delay_ns_;
    } else {
      long_sent_ = true;
      next_repeat_ = kNever;
    }
  }
  if (stable_ && raw_ == stable_) {  // held, not in the middle of a release's bounce
    if (!long_sent_ && now >= pressed_at_ + long_ns_) {
      emit(Action::long_press, pressed_at_ + long_ns_);
      long_sent_ = true;
    }
    if (next_repeat_ != kNever && now >= next_repeat_) {
      emit(Action::repeat, next_repeat_);
      next_repeat_ += interval_ns_;
      if (now >= next_repeat_) next_repeat_ += ((now - next_repeat_) / interval_ns_ + 1) * interval_ns_;
    }
  }
  return n;
}

TimeNs Debouncer::next_deadline() const {
  if (raw_ != stable_) return last_edge_ + debounce_ns_;
  TimeNs t = kNever;
  if (stable_ && !long_sent_) t = pressed_at_ + long_ns_;
  if (stable_ && next_repeat_ < t) t = next_repeat_;
  return t;
}

}  // namespace arkiosk::gpio
