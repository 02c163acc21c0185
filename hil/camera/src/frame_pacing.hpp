#pragma once
// Paces an emulated camera's frames as a real camera's: frame n is due at
// start + n / rate. Shared by the scene camera and the target camera.
#include <chrono>
#include <string>
#include <thread>

#include "arkiosk/core/error.hpp"
#include "arkiosk/core/time.hpp"

namespace arkiosk::hil::detail {

// Sleeps until frame `sequence` is due, or fails (timeout) after `timeout_ns` when it is
// due later than that; rate 0 never waits. `who` names the camera in the message.
inline Status wait_for_frame(TimeNs start_ns, std::uint64_t sequence, double rate_hz, TimeNs timeout_ns,
                             const std::string& who) {
  if (rate_hz <= 0) return {};
  const TimeNs due = start_ns + s_to_ns(static_cast<double>(sequence) / rate_hz);
  const TimeNs now = monotonic_ns();
  if (due - now > timeout_ns) {
    std::this_thread::sleep_for(std::chrono::nanoseconds(timeout_ns));
    return fail(Errc::timeout, who + ": the next frame is not due yet");
  }
  if (due > now) std::this_thread::sleep_for(std::chrono::nanoseconds(due - now));
  return {};
}

}  // namespace arkiosk::hil::detail
