#include "arkiosk/tracker/hid_tracker.hpp"

#include <cwchar>
#include <mutex>

#include <hidapi.h>
#include <libusb.h>

#include "arkiosk/protocol/tracker.h"

namespace arkiosk::tracker {
namespace {

std::string narrow(const wchar_t* w) {
  std::string out;
  for (; w != nullptr && *w != 0; ++w) out.push_back(*w < 128 ? static_cast<char>(*w) : '?');
  return out;
}

std::string hid_message(hid_device* device) {
  const std::string m = narrow(hid_error(device));
  return m.empty() ? "no detail from hidapi" : m;
}

Status ensure_hidapi() {
  static std::once_flag once;
  static int rc = 0;
  std::call_once(once, [] { rc = hid_init(); });
  if (rc != 0) return fail(Errc::device, "hidapi failed to initialise: " + hid_message(nullptr));
  return {};
}

}  // namespace

Result<std::vector<TrackerDescriptor>> list_trackers() {
  if (auto ok = ensure_hidapi(); !ok) return tl::unexpected(ok.error());
  std::vector<TrackerDescriptor> out;
  hid_device_info* list = hid_enumerate(AKT_USB_VID, AKT_USB_PID);
  for (hid_device_info* d = list; d != nullptr; d = d->next) {
    out.push_back({d->path, narrow(d->serial_number), narrow(d->product_string)});
  }
  hid_free_enumeration(list);
  return out;
}

std::vector<std::string> usb_trackers() {
  std::vector<std::string> out;
  libusb_context* context = nullptr;
  if (libusb_init(&context) != 0) return out;
  libusb_device** devices = nullptr;
  const ssize_t n = libusb_get_device_list(context, &devices);
  for (ssize_t i = 0; i < n; ++i) {
    libusb_device_descriptor d{};
    if (libusb_get_device_descriptor(devices[i], &d) != 0) continue;
    if (d.idVendor != AKT_USB_VID || d.idProduct != AKT_USB_PID) continue;
    std::uint8_t ports[8];
    const int depth = libusb_get_port_numbers(devices[i], ports, sizeof ports);
    std::string where = "bus " + std::to_string(libusb_get_bus_number(devices[i])) + " port ";
    for (int p = 0; p < depth; ++p) where += (p > 0 ? "." : "") + std::to_string(ports[p]);
    out.push_back(where);
  }
  if (n >= 0) libusb_free_device_list(devices, 1);
  libusb_exit(context);
  return out;
}

std::string unbound_trackers_message(const std::vector<TrackerDescriptor>& listed) {
  if (!listed.empty()) return {};
  const auto usb = usb_trackers();
  if (usb.empty()) return {};
  std::string where;
  for (const auto& u : usb) where += (where.empty() ? "" : ", ") + u;
  return "a tracker (USB 1209:000a) is on USB (" + where +
         ") but has no HID node: the kernel's HID driver did not take it (a broken report descriptor, "
         "or usbhid not loaded); see the kernel's log (dmesg)";
}

Result<std::unique_ptr<HidTracker>> HidTracker::open(std::string_view serial) {
  auto found = list_trackers();
  if (!found) return tl::unexpected(found.error());
  const TrackerDescriptor* chosen = nullptr;
  std::string attached;
  for (const auto& d : *found) {
    attached += (attached.empty() ? "" : ", ") + d.serial + " at " + d.path;
    if (serial.empty() || d.serial == serial) {
      if (chosen != nullptr && serial.empty()) {
        return fail(Errc::invalid_argument,
                    "several trackers are attached (" + attached + "...); choose one by serial");
      }
      if (chosen == nullptr) chosen = &d;
    }
  }
  if (chosen == nullptr) {
    return fail(Errc::not_found,
                serial.empty() ? std::string("no tracker (USB 1209:000a) is attached")
                               : "no tracker with serial '" + std::string(serial) +
                                     "' is attached" +
                                     (attached.empty() ? "" : " (attached: " + attached + ")"));
  }
  hid_device* device = hid_open_path(chosen->path.c_str());
  if (device == nullptr) {
    return fail(Errc::device, "cannot open tracker " + chosen->serial + " at " + chosen->path +
                                  ": " + hid_message(nullptr));
  }
  std::unique_ptr<HidTracker> tracker(new HidTracker(device, chosen->path));

  std::uint8_t info[AKT_INFO_REPORT_SIZE] = {AKT_REPORT_INFO};
  const int n = hid_get_feature_report(device, info, sizeof info);
  if (n < 0) {
    return fail(Errc::device, "tracker at " + chosen->path + " did not answer GET_INFO: " +
                                  hid_message(device));
  }
  auto parsed = parse_info_report(std::span(info, static_cast<std::size_t>(n)));
  if (!parsed) return tl::unexpected(parsed.error());
  if (auto ok = check_protocol_version(*parsed); !ok) return tl::unexpected(ok.error());
  tracker->info_ = *parsed;
  return tracker;
}

HidTracker::~HidTracker() { hid_close(device_); }

Status HidTracker::set_rate(unsigned rate_hz) {
  if (rate_hz < info_.min_rate_hz || rate_hz > info_.max_rate_hz) {
    return fail(Errc::invalid_argument, "tracker rate " + std::to_string(rate_hz) +
                                            " Hz is outside what " + info_.serial +
                                            " supports (" + std::to_string(info_.min_rate_hz) +
                                            "-" + std::to_string(info_.max_rate_hz) + " Hz)");
  }
  std::uint8_t report[AKT_RATE_REPORT_SIZE] = {AKT_REPORT_RATE};
  akt_put_u16(report + AKT_RATE_OFF_HZ, static_cast<std::uint16_t>(rate_hz));
  if (hid_send_feature_report(device_, report, sizeof report) < 0) {
    return fail(Errc::device, "tracker " + info_.serial + " refused rate " +
                                  std::to_string(rate_hz) + " Hz: " + hid_message(device_));
  }
  info_.rate_hz = rate_hz;
  return {};
}

Result<std::optional<std::vector<std::uint8_t>>> HidTracker::read(int timeout_ms) {
  std::vector<std::uint8_t> buffer(64);
  const int n = hid_read_timeout(device_, buffer.data(), buffer.size(), timeout_ms);
  if (n < 0) {
    return fail(Errc::device, "tracker " + info_.serial + " at " + path_ +
                                  " stopped answering: " + hid_message(device_));
  }
  if (n == 0) return std::optional<std::vector<std::uint8_t>>();
  buffer.resize(static_cast<std::size_t>(n));
  return std::optional(std::move(buffer));
}

}  // namespace arkiosk::tracker
