#pragma once
// Frame timing every display keeps for stats(): intervals between presents and, on KMS,
// the time spent waiting for the previous flip.
#include <algorithm>

#include "arkiosk/core/time.hpp"
#include "arkiosk/display/display.hpp"

namespace arkiosk::display::detail {

class StatsRecorder {
 public:
  // refresh_hz > 0 counts intervals over 1.5 periods as late (a missed vblank).
  explicit StatsRecorder(double refresh_hz = 0) : late_ms_(refresh_hz > 0 ? 1500.0 / refresh_hz : 0) {}

  void presented(TimeNs now) {
    if (s_.frames > 0) {
      const double ms = static_cast<double>(now - last_) * 1e-6;
      sum_ms_ += ms;
      s_.interval_ms_max = std::max(s_.interval_ms_max, ms);
      if (late_ms_ > 0 && ms > late_ms_) ++s_.late;
    }
    last_ = now;
    ++s_.frames;
  }
  void waited(double ms) { s_.wait_ms_max = std::max(s_.wait_ms_max, ms); }

  PresentStats stats() const {
    PresentStats out = s_;
    if (s_.frames > 1) out.interval_ms_mean = sum_ms_ / static_cast<double>(s_.frames - 1);
    return out;
  }

 private:
  double late_ms_;
  PresentStats s_;
  TimeNs last_ = 0;
  double sum_ms_ = 0;
};

}  // namespace arkiosk::display::detail
