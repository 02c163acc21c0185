#pragma once
// Where TrackerStream's reports come from: the live USB tracker (HidTracker) or a
// recording played back in real time (ReplaySource). Both behind one interface, so a
// replay runs the same parser, clock mapping and histories as the device.
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "arkiosk/core/error.hpp"
#include "arkiosk/tracker/report.hpp"

namespace arkiosk::tracker {

class ReportSource {
 public:
  virtual ~ReportSource() = default;
  virtual const DeviceInfo& info() const = 0;
  virtual const std::string& path() const = 0;  // for messages: a device node or a file
  virtual Status set_rate(unsigned rate_hz) = 0;
  // One raw report, or empty after timeout_ms; an error when the source is gone.
  virtual Result<std::optional<std::vector<std::uint8_t>>> read(int timeout_ms) = 0;
};

using SourceOpener = std::function<Result<std::unique_ptr<ReportSource>>()>;

}  // namespace arkiosk::tracker
