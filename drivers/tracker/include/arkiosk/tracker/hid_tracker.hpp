#pragma once
// The USB HID tracker through hidapi (hidraw backend): enumeration by VID/PID and
// serial, open with the GET_INFO handshake, feature requests, and raw report reads.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "arkiosk/core/error.hpp"
#include "arkiosk/tracker/report.hpp"
#include "arkiosk/tracker/report_source.hpp"

typedef struct hid_device_ hid_device;  // hidapi's handle, kept out of this header

namespace arkiosk::tracker {

struct TrackerDescriptor {
  std::string path;     // /dev/hidrawN
  std::string serial;
  std::string product;
};

// Every attached tracker (VID 0x1209, PID 0x000A).
Result<std::vector<TrackerDescriptor>> list_trackers();

// The trackers on USB as libusb sees them, below the HID layer: "bus 1 port 1.2" each.
// When hidapi lists none of them, the kernel gave them no HID node (their HID driver
// refused them, as it refuses a broken report descriptor, or usbhid is not loaded), and
// a command can say so instead of "not attached". Empty when libusb cannot look.
std::vector<std::string> usb_trackers();
// The message for a tracker that is on USB but has no HID node, or empty if none is;
// `listed` is what list_trackers() found (libusb looks only when it found none).
std::string unbound_trackers_message(const std::vector<TrackerDescriptor>& listed);

class HidTracker final : public ReportSource {
 public:
  // Opens the tracker with this serial, or the only one when serial is empty (several
  // attached and no serial is an error that lists them). Then reads INFO and refuses
  // a protocol version other than ours.
  static Result<std::unique_ptr<HidTracker>> open(std::string_view serial = {});
  ~HidTracker() override;
  HidTracker(const HidTracker&) = delete;
  HidTracker& operator=(const HidTracker&) = delete;

  const DeviceInfo& info() const override { return info_; }
  const std::string& path() const override { return path_; }

  Status set_rate(unsigned rate_hz) override;

  // One input report, or empty after timeout_ms; an error when the device is gone.
  Result<std::optional<std::vector<std::uint8_t>>> read(int timeout_ms) override;

 private:
  HidTracker(hid_device* device, std::string path) : device_(device), path_(std::move(path)) {}
  hid_device* device_;
  std::string path_;
  DeviceInfo info_;
};

}  // namespace arkiosk::tracker
