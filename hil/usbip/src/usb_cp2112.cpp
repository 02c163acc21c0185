#include "arkiosk/hil_usbip/usb_cp2112.hpp"

#include <algorithm>
#include <cerrno>
#include <mutex>
#include <string>
#include <utility>

namespace arkiosk::hil::usbip {
namespace {

// USB 2.0 chapter 9 and HID 1.11 class requests.
constexpr std::uint8_t kGetStatus = 0x00, kGetDescriptor = 0x06, kGetConfiguration = 0x08,
                       kSetConfiguration = 0x09, kGetInterface = 0x0A, kSetInterface = 0x0B;
constexpr std::uint8_t kHidGetReport = 0x01, kHidSetReport = 0x09, kHidSetIdle = 0x0A;
constexpr std::uint8_t kTypeMask = 0x60, kTypeStandard = 0x00, kTypeClass = 0x20;
constexpr std::uint8_t kRecipientMask = 0x1F, kRecipientDevice = 0, kRecipientInterface = 1;
constexpr std::uint8_t kDtDevice = 1, kDtConfig = 2, kDtString = 3, kDtHid = 0x21, kDtHidReport = 0x22;
constexpr std::uint8_t kFeatureReport = 3;

// The CP2112's feature reports (AN495 table 2) that hid-cp2112 uses for GPIO, with
// their lengths counting the report ID.
constexpr std::uint8_t kGpioConfig = 0x02, kGpioGet = 0x03, kGpioSet = 0x04, kVersion = 0x05,
                       kSmbusConfig = 0x06, kLockByte = 0x20;
constexpr std::size_t kGpioConfigLength = 5, kGpioGetLength = 2, kGpioSetLength = 3, kVersionLength = 3,
                      kSmbusConfigLength = 14, kLockByteLength = 2;
constexpr std::uint8_t kPartNumber = 0x0C, kDeviceVersion = 0x03;  // what a CP2112 reports

// A vendor-defined collection with the feature reports above and the two SMBus input
// reports (0x13 data read response, 0x16 transfer status response): the driver parses
// it and then talks by report ID alone.
std::vector<std::uint8_t> report_descriptor() {
  std::vector<std::uint8_t> d = {0x06, 0x00, 0xFF,  // Usage Page (vendor 0xFF00)
                                 0x09, 0x01,        // Usage (1)
                                 0xA1, 0x01,        // Collection (Application)
                                 0x15, 0x00,        // Logical Minimum (0)
                                 0x26, 0xFF, 0x00,  // Logical Maximum (255)
                                 0x75, 0x08};       // Report Size (8)
  const auto report = [&](std::uint8_t id, std::size_t length, std::uint8_t main_item) {
    d.insert(d.end(), {0x85, id, 0x95, std::uint8_t(length - 1), 0x09, 0x01, main_item, 0x02});
  };
  for (auto [id, length] : {std::pair{kGpioConfig, kGpioConfigLength}, {kGpioGet, kGpioGetLength},
                            {kGpioSet, kGpioSetLength}, {kVersion, kVersionLength},
                            {kSmbusConfig, kSmbusConfigLength}, {kLockByte, kLockByteLength}})
    report(id, length, 0xB1);  // Feature (Data, Variable, Absolute)
  report(0x13, 64, 0x81);      // Input: SMBus data read response
  report(0x16, 7, 0x81);       // Input: SMBus transfer status response
  d.push_back(0xC0);           // End Collection
  return d;
}

std::vector<std::uint8_t> device_descriptor() {
  return {18, kDtDevice, 0x00, 0x02,  // USB 2.0
          0x00, 0x00, 0x00, 64,       // class per interface, ep0 64 bytes
          std::uint8_t(kCp2112Vendor & 0xFF), std::uint8_t(kCp2112Vendor >> 8),
          std::uint8_t(kCp2112Product & 0xFF), std::uint8_t(kCp2112Product >> 8),
          0x00, 0x01, 1, 2, 3, 1};  // bcdDevice 1.00, strings, one configuration
}

// Configuration 1: one HID interface, interrupt IN 0x81 and OUT 0x01, 64 bytes, 1 ms.
std::vector<std::uint8_t> config_descriptor(std::size_t report_length) {
  return {9, kDtConfig, 41, 0, 1, 1, 0, 0x80, 50,
          9, 4, 0, 0, 2, 0x03, 0, 0, 0,
          9, kDtHid, 0x11, 0x01, 0, 1, kDtHidReport, std::uint8_t(report_length & 0xFF),
          std::uint8_t(report_length >> 8),
          7, 5, 0x81, 0x03, 64, 0, 1,
          7, 5, 0x01, 0x03, 64, 0, 1};
}

const std::string kStrings[] = {"Silicon Laboratories", "CP2112 HID USB-to-SMBus Bridge", "AKB-USBIP-0001"};

}  // namespace

struct UsbCp2112::Impl {
  mutable std::mutex mutex;
  std::vector<std::uint8_t> report = report_descriptor();
  bool configured = false;
  std::uint8_t direction = 0;   // 1: output
  std::uint8_t push_pull = 0;   // 1: push-pull, 0: open drain
  std::uint8_t special = 0;     // the special functions of GPIO.0, .1 and .7
  std::uint8_t clock_divider = 0;
  std::uint8_t latch = 0xFF;    // the output latch
  std::uint8_t inputs = 0xFF;   // what the circuit drives: pull-ups, no button pressed
  std::array<std::uint8_t, kSmbusConfigLength> smbus = {kSmbusConfig, 0x00, 0x01, 0x86, 0xA0, 0x02, 0, 0, 0, 0, 0,
                                                        0, 0, 0};  // 100 kHz, address 0x02, no timeouts
  std::vector<TimeNs> reads;
  UsbCp2112Counters counters;

  std::uint8_t levels() const { return std::uint8_t((latch & direction) | (inputs & ~direction)); }

  ControlReply refuse() {
    ++counters.refused;
    return ControlReply::stall();
  }

  ControlReply get_feature(std::uint8_t id) {
    switch (id) {
      case kGpioConfig: return {0, {kGpioConfig, direction, push_pull, special, clock_divider}};
      case kGpioGet:
        ++counters.level_reads;
        if (reads.size() < 1'000'000) reads.push_back(monotonic_ns());
        return {0, {kGpioGet, levels()}};
      case kVersion: return {0, {kVersion, kPartNumber, kDeviceVersion}};
      case kSmbusConfig: return {0, {smbus.begin(), smbus.end()}};
      case kLockByte: return {0, {kLockByte, 0xFF}};  // nothing locked: the strings may be written
      default: return refuse();
    }
  }

  ControlReply set_feature(std::uint8_t id, std::span<const std::uint8_t> data) {
    const auto length_is = [&](std::size_t n) { return data.size() == n && data[0] == id; };
    switch (id) {
      case kGpioConfig:
        if (!length_is(kGpioConfigLength)) return refuse();
        direction = data[1];
        push_pull = data[2];
        special = data[3];
        clock_divider = data[4];
        ++counters.config_writes;
        return {};
      case kGpioSet:
        if (!length_is(kGpioSetLength)) return refuse();
        latch = std::uint8_t((latch & ~data[2]) | (data[1] & data[2]));  // value under the mask
        ++counters.latch_writes;
        return {};
      case kSmbusConfig:
        if (!length_is(kSmbusConfigLength)) return refuse();
        std::copy(data.begin(), data.end(), smbus.begin());
        return {};
      default: return refuse();
    }
  }

  ControlReply control(const SetupPacket& s, std::span<const std::uint8_t> data) {
    const std::lock_guard lock(mutex);
    const std::uint8_t type = s.request_type & kTypeMask, recipient = s.request_type & kRecipientMask;
    const std::uint8_t high = std::uint8_t(s.value >> 8), low = std::uint8_t(s.value & 0xFF);
    if (type == kTypeStandard) {
      switch (s.request) {
        case kGetDescriptor:
          if (recipient == kRecipientDevice) {
            if (high == kDtDevice) return {0, device_descriptor()};
            if (high == kDtConfig) return {0, config_descriptor(report.size())};
            if (high == kDtString) {
              auto text = string_descriptor(low, kStrings);
              return text.empty() ? refuse() : ControlReply{0, std::move(text)};
            }
            return ControlReply::stall();  // the device qualifier: full speed only
          }
          if (recipient == kRecipientInterface && high == kDtHidReport) return {0, report};
          if (recipient == kRecipientInterface && high == kDtHid) {
            auto config = config_descriptor(report.size());
            return {0, {config.begin() + 18, config.begin() + 27}};
          }
          return refuse();
        case kSetConfiguration:
          if (s.value > 1) return refuse();
          configured = s.value == 1;
          return {};
        case kGetConfiguration: return {0, {std::uint8_t(configured ? 1 : 0)}};
        case kGetStatus: return {0, {0, 0}};
        case kGetInterface: return {0, {0}};
        case kSetInterface: return s.value == 0 ? ControlReply{} : refuse();
        default: return refuse();
      }
    }
    if (type == kTypeClass && recipient == kRecipientInterface) {
      if (s.request == kHidSetIdle) return {};
      if (high != kFeatureReport) return refuse();  // no input or output report is read over ep0
      if (s.request == kHidGetReport) return get_feature(low);
      if (s.request == kHidSetReport) return set_feature(low, data);
    }
    return refuse();
  }
};

UsbCp2112::UsbCp2112() : impl_(std::make_unique<Impl>()) {}
UsbCp2112::~UsbCp2112() = default;

void UsbCp2112::set_input(int line, bool high) {
  if (line < 0 || line >= kCp2112Lines) return;
  const std::lock_guard lock(impl_->mutex);
  const std::uint8_t bit = std::uint8_t(1u << line);
  impl_->inputs = std::uint8_t(high ? impl_->inputs | bit : impl_->inputs & ~bit);
}

bool UsbCp2112::level(int line) const {
  if (line < 0 || line >= kCp2112Lines) return false;
  const std::lock_guard lock(impl_->mutex);
  return (impl_->levels() >> line) & 1u;
}

std::vector<TimeNs> UsbCp2112::take_level_reads() {
  const std::lock_guard lock(impl_->mutex);
  return std::exchange(impl_->reads, {});
}

UsbCp2112Counters UsbCp2112::counters() const {
  const std::lock_guard lock(impl_->mutex);
  return impl_->counters;
}

ControlReply UsbCp2112::control(const SetupPacket& setup, std::span<const std::uint8_t> out_data) {
  return impl_->control(setup, out_data);
}

std::int32_t UsbCp2112::out(std::uint8_t, std::span<const std::uint8_t>) {
  // SMBus requests: this emulation has no SMBus, and says so with a stall.
  const std::lock_guard lock(impl_->mutex);
  ++impl_->counters.refused;
  return -EPIPE;
}

}  // namespace arkiosk::hil::usbip
