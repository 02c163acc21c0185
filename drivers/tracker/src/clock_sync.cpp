#include "arkiosk/tracker/clock_sync.hpp"

#include <algorithm>

namespace arkiosk::tracker {

TimeNs ClockSync::to_host(std::uint32_t device_us, TimeNs host_read_ns) {
  if (!started_) {
    started_ = true;
    device_us_ = device_us;
    last_device_us_ = device_us;
    offset_ns_ = static_cast<double>(host_read_ns - device_us_ * 1000);
    return host_read_ns;
  }
  // Unwrap: the signed difference is right as long as reports come within 35 minutes.
  const std::int32_t step_us = static_cast<std::int32_t>(device_us - last_device_us_);
  device_us_ += step_us;
  last_device_us_ = device_us;
  const double observed = static_cast<double>(host_read_ns - device_us_ * 1000);
  const double ceiling = offset_ns_ + max_rise_ * 1000.0 * std::max(step_us, 0);
  offset_ns_ = std::min(observed, ceiling);
  return device_us_ * 1000 + static_cast<TimeNs>(offset_ns_);
}

}  // namespace arkiosk::tracker
