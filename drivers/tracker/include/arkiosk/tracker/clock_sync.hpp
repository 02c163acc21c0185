#pragma once
// Maps the tracker's wrapping 32-bit microsecond clock onto host CLOCK_MONOTONIC ns.
//
// The host stamps each report when it reads it; that stamp is the device time plus a
// fixed offset plus a transport delay that is never negative. So the smallest observed
// (host - device) is the best estimate of the offset: it drops at once to a new
// minimum, and rises slowly so it follows a device clock that runs slow.
#include <cstdint>

#include "arkiosk/core/time.hpp"

namespace arkiosk::tracker {

class ClockSync {
 public:
  // rise_per_sample: how far the estimate may creep up per report, as a fraction of the
  // excess; 1e-3 follows 100 ppm of drift at 1 kHz with well under 0.1 ms of lag.
  explicit ClockSync(double rise_per_sample = 1e-3) : rise_(rise_per_sample) {}

  // Feeds one report; returns its device time on the host clock.
  TimeNs to_host(std::uint32_t device_us, TimeNs host_read_ns);

  // Forgets everything (after a reconnect the device clock starts over).
  void reset() { started_ = false; }

  TimeNs offset_ns() const { return static_cast<TimeNs>(offset_ns_); }

 private:
  double rise_;
  bool started_ = false;
  std::uint32_t last_device_us_ = 0;
  std::int64_t device_us_ = 0;  // unwrapped
  double offset_ns_ = 0;
};

}  // namespace arkiosk::tracker
