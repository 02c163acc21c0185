#pragma once
// Maps the tracker's wrapping 32-bit microsecond clock onto host CLOCK_MONOTONIC ns.
//
// The host stamps each report when it reads it; that stamp is the device time plus a
// fixed offset plus a transport delay that is never negative. So the smallest observed
// (host - device) is the best estimate of the offset: it drops at once to a new
// minimum, and may rise only as fast as a crystal can drift, so that a burst of late
// reads (a host stall) cannot drag it up, while a device clock that runs slow is
// still followed.
#include <cstdint>

#include "arkiosk/core/time.hpp"

namespace arkiosk::tracker {

class ClockSync {
 public:
  // max_drift_ppm: the fastest the offset may rise, in ns per ms of device time. A
  // crystal is within about 100 ppm; 1000 leaves margin.
  explicit ClockSync(double max_drift_ppm = 1000.0) : max_rise_(max_drift_ppm * 1e-6) {}

  // Feeds one report; returns its device time on the host clock.
  TimeNs to_host(std::uint32_t device_us, TimeNs host_read_ns);

  // Forgets everything (after a reconnect the device clock starts over).
  void reset() { started_ = false; }

  TimeNs offset_ns() const { return static_cast<TimeNs>(offset_ns_); }

 private:
  double max_rise_;  // offset rise allowed per ns of device time
  bool started_ = false;
  std::uint32_t last_device_us_ = 0;
  std::int64_t device_us_ = 0;  // unwrapped
  double offset_ns_ = 0;
};

}  // namespace arkiosk::tracker
