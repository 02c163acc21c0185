#pragma once
// The one place that knows libgpiod's API: a line requested for both-edge events, its
// level, and its edges with the kernel's timestamps. The v1 API (libgpiod 1.6, Debian
// 12) is gpiod_v1.cpp, the v2 API (libgpiod 2: Debian 13, Yocto) gpiod_v2.cpp; CMake
// builds the one that matches the libgpiod pkg-config finds.
#include <filesystem>
#include <memory>
#include <span>
#include <string>

#include "arkiosk/core/error.hpp"
#include "arkiosk/core/time.hpp"
#include "arkiosk/gpio/buttons.hpp"

namespace arkiosk::gpio::detail {

struct RawEdge {
  TimeNs t_ns = 0;  // CLOCK_MONOTONIC
  bool high = false;
};

class LineEvents {
 public:
  virtual ~LineEvents() = default;
  virtual int fd() const = 0;        // readable (poll) when edges are waiting
  virtual Result<bool> level() = 0;  // the line's physical level: true is high
  // The edges waiting, oldest first (call when fd() is readable: it blocks otherwise).
  virtual Result<std::size_t> read(std::span<RawEdge> out) = 0;
  virtual const std::string& name() const = 0;  // "gpiochip0 line 17 'BTN_OK'", for messages
  // Edges the kernel dropped from a full queue, as far as the API can tell (v2 numbers
  // its events; v1 cannot tell).
  virtual std::uint64_t lost() const { return 0; }
};

// Opens the chip, finds the line (by name, or by offset when `line` is a number) and
// requests both-edge events as `consumer`. Fails naming the chip and line.
Result<std::unique_ptr<LineEvents>> open_line_events(const LineConfig& line, const std::string& consumer);

// The libgpiod this process loaded, as it reports itself ("libgpiod 1.6.3").
std::string library_version();

// Whether a configured line or chip is a number (an offset), not a name.
inline bool is_number(const std::string& s) {
  if (s.empty() || s.size() > 6) return false;
  for (char c : s)
    if (c < '0' || c > '9') return false;
  return true;
}

// Whether any GPIO chip node exists. A lookup tries several opens by name, label and
// number; with no chip at all the answer needs none. (It matters under umockdev 0.17:
// its preload leaks a socket for every failed open of a /dev node, and aborts after 50,
// which a kiosk retrying its missing buttons every second reached in under a minute.)
inline bool any_gpio_chip() {
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator("/dev", ec))
    if (entry.path().filename().string().starts_with("gpiochip")) return true;
  return false;
}

// A kernel event time on CLOCK_MONOTONIC: older kernels stamp v1 events on
// CLOCK_REALTIME, so a time nearer the realtime clock is carried over.
inline TimeNs to_monotonic(TimeNs kernel_ns, TimeNs monotonic_now, TimeNs realtime_now) {
  const TimeNs from_mono = kernel_ns > monotonic_now ? kernel_ns - monotonic_now : monotonic_now - kernel_ns;
  const TimeNs from_real = kernel_ns > realtime_now ? kernel_ns - realtime_now : realtime_now - kernel_ns;
  return from_mono <= from_real ? kernel_ns : kernel_ns - (realtime_now - monotonic_now);
}

}  // namespace arkiosk::gpio::detail
