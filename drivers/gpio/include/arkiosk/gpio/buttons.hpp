#pragma once
// The four field buttons (Up, Down, OK, Back) on GPIO lines, for calibration from the
// on-screen menu. A pure debouncer turns each line's raw edges (bounce and all) into
// press, release, long-press and auto-repeat events; GpioButtons reads the lines through
// libgpiod (both-edge events, kernel timestamps) on a thread of its own and feeds it.
// The libgpiod calls sit behind one small adapter (src/line_events.hpp), so that the
// v2 API of the Yocto releases is one more file beside the v1 one Debian 12 has.
#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "arkiosk/core/error.hpp"
#include "arkiosk/core/time.hpp"

namespace arkiosk::gpio {

enum class Button : std::uint8_t { up, down, ok, back };
inline constexpr std::size_t kButtonCount = 4;
std::string_view to_string(Button button);  // "up", "down", "ok", "back"

enum class Action : std::uint8_t {
  press,       // the contact closed and stayed closed for the debounce time
  release,     // it opened and stayed open
  long_press,  // held for the long-press time (once per press)
  repeat,      // held past the repeat delay: once per repeat interval
};
std::string_view to_string(Action action);

struct ButtonEvent {
  Button button = Button::ok;
  Action action = Action::press;
  TimeNs t_ns = 0;  // CLOCK_MONOTONIC: the first edge of a press or release; the due time of the others
};

struct ButtonTiming {
  double debounce_ms = 20.0;         // a level must hold this long after its last edge to count
  double long_press_ms = 0.0;        // 0: no long press
  double repeat_delay_ms = 0.0;      // 0: no auto-repeat
  double repeat_interval_ms = 150.0;
};
// Fails naming the field unless every time is finite, debounce in (0, 1000] ms, the
// long press and the repeat delay 0 or longer than the debounce, the interval >= 10 ms,
// and none of them over a minute.
Status check_timing(const ButtonTiming& timing);

// One button's debouncer: pure, no clock of its own, no allocation. Edges go in as they
// were stamped; advance(now) gives the events due by now, in time order.
class Debouncer {
 public:
  struct Transition {
    Action action;
    TimeNs t_ns;
  };
  static constexpr TimeNs kNever = std::numeric_limits<TimeNs>::max();

  explicit Debouncer(const ButtonTiming& timing = {}, bool pressed_at_start = false);

  // A raw level at t (pressed: the contact is closed, active-low already undone). A
  // repeated level is ignored; an edge stamped before the last one counts at the last.
  void edge(TimeNs t_ns, bool pressed);
  // The events due by `now`, written to `out` in order (at most 3 per call: a change,
  // a long press, one repeat; repeats missed by a late call are skipped, not bunched).
  std::size_t advance(TimeNs now, std::span<Transition> out);
  // When advance() next has something to do (kNever when nothing is pending).
  TimeNs next_deadline() const;
  bool pressed() const { return stable_; }

 private:
  TimeNs debounce_ns_, long_ns_, delay_ns_, interval_ns_;
  bool raw_, stable_;
  TimeNs last_edge_ = 0;    // the newest raw edge
  TimeNs burst_start_ = 0;  // the first edge away from the stable level
  TimeNs pressed_at_ = 0;
  bool long_sent_ = false;
  TimeNs next_repeat_ = kNever;
};

// Where a button is wired. `chip`: a gpiochip name, path or number ("gpiochip0",
// "/dev/gpiochip0", "0"); `line`: the line's name (as the board names it) or its offset.
struct LineConfig {
  std::string chip = "gpiochip0";
  std::string line;
  bool active_low = true;  // pressed pulls the line low (a switch to ground with a pull-up)
};

struct ButtonsConfig {
  std::array<LineConfig, kButtonCount> lines;  // by Button
  std::array<ButtonTiming, kButtonCount> timing;
  std::string consumer = "arkiosk";  // the name the kernel shows as the lines' user
};

struct ButtonsStats {
  std::uint64_t edges = 0;   // raw edges read from the kernel
  std::uint64_t events = 0;  // events delivered
  std::uint64_t read_errors = 0;
  std::uint64_t lost_edges = 0;  // dropped by the kernel from a full queue (libgpiod 2 sees them)
  std::string status;        // what happened last, for people
};

class GpioButtons {
 public:
  // Called on the reader thread for each event; keep it short (push to a queue).
  using Listener = std::function<void(const ButtonEvent&)>;

  // Opens every line (naming the button, chip and line that fails), reads their levels,
  // and starts the reader thread. Fails when built without libgpiod.
  static Result<std::unique_ptr<GpioButtons>> open(const ButtonsConfig& config, Listener listener);
  ~GpioButtons();  // stops
  GpioButtons(const GpioButtons&) = delete;
  GpioButtons& operator=(const GpioButtons&) = delete;
  void stop();  // no listener call comes after it returns; idempotent
  ButtonsStats stats() const;

  struct Impl;

 private:
  explicit GpioButtons(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// The libgpiod the buttons run on, as the loaded library reports itself
// ("libgpiod 2.1.3"), for summaries and support; empty in a build without libgpiod.
std::string library_version();

}  // namespace arkiosk::gpio
