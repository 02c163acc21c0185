#include <sched.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <mutex>
#include <thread>
#include <vector>

#include "arkiosk/core/time.hpp"
#include "arkiosk/firmware/tracker.h"
#include "arkiosk/firmware/usb_descriptors.h"
#include "arkiosk/firmware_host/host_port.h"
#include "arkiosk/hil_usbip/usb_tracker.hpp"

namespace arkiosk::hil::usbip {
namespace {

// USB 2.0 chapter 9 and HID 1.11 class requests.
constexpr std::uint8_t kGetStatus = 0x00, kClearFeature = 0x01, kSetFeature = 0x03, kGetDescriptor = 0x06,
                       kGetConfiguration = 0x08, kSetConfiguration = 0x09, kGetInterface = 0x0A,
                       kSetInterface = 0x0B;
constexpr std::uint8_t kHidGetReport = 0x01, kHidGetIdle = 0x02, kHidSetReport = 0x09, kHidSetIdle = 0x0A;
constexpr std::uint8_t kTypeMask = 0x60, kTypeStandard = 0x00, kTypeClass = 0x20;
constexpr std::uint8_t kRecipientMask = 0x1F, kRecipientDevice = 0, kRecipientInterface = 1,
                       kRecipientEndpoint = 2;
constexpr std::uint8_t kDeviceQualifier = 0x06;
constexpr std::uint8_t kHidFeatureReport = 3;

std::vector<std::uint8_t> bytes(const std::uint8_t* p, std::size_t n) { return {p, p + n}; }

}  // namespace

struct UsbTracker::Impl {
  Motion motion;
  UsbTrackerOptions options;

  mutable std::mutex mutex;  // the firmware core and everything below
  mutable akt_host_clock clock{};
  akt_tracker firmware{};
  Server* server = nullptr;  // while powered on
  bool configured = false;
  bool halted = false;       // the IN endpoint's halt feature (stall until cleared)
  std::array<std::uint8_t, AKT_POSE_REPORT_SIZE> slot{};
  std::size_t slot_length = 0;
  bool slot_full = false;
  std::uint64_t delivered = 0;
  TimeNs last_in_ns = 0;  // when a report last completed an IN transfer
  std::vector<std::uint16_t> refused_log;  // the sequence numbers the firmware refused
  std::uint32_t malformed_turn = 0;

  std::atomic<bool> running{false};
  std::thread loop;

  static std::uint32_t hal_now(void* self) { return akt_host_now_us(&static_cast<Impl*>(self)->clock); }
  static void hal_sensors(void* self, akt_receiver_sample* samples, std::uint8_t* buttons) {
    auto* impl = static_cast<Impl*>(self);
    *buttons = 0;
    impl->motion(akt_host_now_us(&impl->clock) * 1e-6, samples, buttons);
  }
  static bool hal_send(void* self, const std::uint8_t* report, std::size_t length) {
    auto* impl = static_cast<Impl*>(self);
    if (impl->queue_report(report, length)) return true;
    // Refused: the host will see this number missing. Kept, so a test can tell these
    // gaps from reports lost on the way (bounded: the first hour at 1 kHz).
    if (impl->refused_log.size() < 3'600'000) impl->refused_log.push_back(akt_get_u16(report + AKT_POSE_OFF_SEQUENCE));
    return false;
  }

  // The faults start once the host has had kFaultAfter good reports, so that a test
  // sees the device work first, however long its client took to start.
  static constexpr std::uint64_t kFaultAfter = 500;
  bool faulty_now() const {
    return options.fault != TrackerFault::none && options.fault != TrackerFault::broken_descriptor &&
           delivered >= kFaultAfter;
  }

  // A bad report of the next kind (mutex held). Only faults that reach a hidraw reader
  // are made: the kernel's HID core drops a report with an unknown ID and pads a short
  // one with zeros to the descriptor's size (so it fails its CRC), measured under 6.1.
  void spoil_slot() {
    const auto reseal = [&] { akt_put_u16(slot.data() + AKT_POSE_OFF_CRC, akt_crc16(slot.data(), AKT_POSE_OFF_CRC)); };
    switch (malformed_turn++ % 3) {
      case 0: slot[AKT_POSE_OFF_CRC] ^= 0x01; break;  // a CRC that does not match
      case 1:                                         // a zero quaternion, sealed with a good CRC
        for (int c = 0; c < 4; ++c) akt_put_i16(slot.data() + AKT_POSE_OFF_RECEIVERS + 9 + 2 * c, 0);
        reseal();
        break;
      default:  // a flag bit the protocol reserves, sealed with a good CRC
        slot[AKT_POSE_OFF_FLAGS] |= 0x80;
        reseal();
        break;
    }
  }

  // The endpoint's one-report buffer (mutex held).
  bool queue_report(const std::uint8_t* report, std::size_t length) {
    if (slot_full) return false;  // the last one has not gone yet: the firmware refuses this one
    std::copy(report, report + length, slot.begin());
    slot_length = length;
    if (options.fault == TrackerFault::malformed && faulty_now()) spoil_slot();
    slot_full = true;
    flush();
    return true;
  }

  // Answers the IN transfers the host has queued (mutex held): the buffered report, or
  // a STALL handshake for each while the endpoint is halted.
  void flush() {
    if (server == nullptr) return;
    if (options.fault == TrackerFault::stall && faulty_now()) halted = true;
    if (halted) {
      while (server->send_in(1, {}, -EPIPE)) {
      }
      return;
    }
    if (slot_full && server->send_in(1, std::span(slot).first(slot_length))) {
      slot_full = false;
      ++delivered;
      last_in_ns = monotonic_ns();
    }
  }

  std::vector<std::uint8_t> report_descriptor() const {
    std::size_t n = 0;
    const std::uint8_t* d = akt_report_descriptor(&n);
    std::vector<std::uint8_t> out(d, d + n);
    // Broken: the last two items are cut, so the collection never ends and the last
    // item's data runs past the end (the HID core refuses to parse it).
    if (options.fault == TrackerFault::broken_descriptor) out.resize(n - 2);
    return out;
  }

  ControlReply descriptor(const SetupPacket& s) {
    const std::uint8_t type = std::uint8_t(s.value >> 8), index = std::uint8_t(s.value & 0xFF);
    std::size_t n = 0;
    switch (type) {
      case AKT_USB_DT_DEVICE: {
        const std::uint8_t* d = akt_usb_device_descriptor(&n);
        return {0, bytes(d, n)};
      }
      case AKT_USB_DT_CONFIG: {
        const std::uint8_t* d = akt_usb_config_descriptor(&n);
        return {0, bytes(d, n)};
      }
      case AKT_USB_DT_STRING: {
        std::array<std::uint8_t, 255> out{};
        n = akt_usb_string_descriptor(index, options.serial.c_str(), out.data(), out.size());
        if (n == 0) return ControlReply::stall();
        return {0, bytes(out.data(), n)};
      }
      case kDeviceQualifier:  // a full-speed-only device has none (USB 2.0 9.6.2)
      default:
        return ControlReply::stall();
    }
  }

  ControlReply interface_descriptor(const SetupPacket& s) {
    const std::uint8_t type = std::uint8_t(s.value >> 8);
    if (type == AKT_USB_DT_HID_REPORT) return {0, report_descriptor()};
    if (type == AKT_USB_DT_HID) {
      std::size_t n = 0;
      const std::uint8_t* config = akt_usb_config_descriptor(&n);
      return {0, bytes(config + 18, 9)};  // after the configuration and interface descriptors
    }
    return ControlReply::stall();
  }

  ControlReply feature(const SetupPacket& s, std::span<const std::uint8_t> data) {
    if ((s.value >> 8) != kHidFeatureReport) return ControlReply::stall();  // only feature reports
    if (s.request == kHidGetReport) {
      std::array<std::uint8_t, 64> buffer{};
      const int n = akt_tracker_get_feature(&firmware, std::uint8_t(s.value & 0xFF), buffer.data(), buffer.size());
      if (n < 0) return ControlReply::stall();
      return {0, bytes(buffer.data(), std::size_t(n))};
    }
    // SET_REPORT: the data starts with the report ID, as the firmware takes it.
    if (akt_tracker_set_feature(&firmware, data.data(), data.size()) != AKT_OK) return ControlReply::stall();
    return {};
  }

  ControlReply control(const SetupPacket& s, std::span<const std::uint8_t> data) {
    const std::lock_guard lock(mutex);
    const std::uint8_t type = s.request_type & kTypeMask, recipient = s.request_type & kRecipientMask;
    if (type == kTypeStandard) {
      switch (s.request) {
        case kGetDescriptor:
          if (recipient == kRecipientDevice) return descriptor(s);
          if (recipient == kRecipientInterface) return interface_descriptor(s);
          return ControlReply::stall();
        case kSetConfiguration:
          if (s.value > AKT_USB_CONFIG_VALUE) return ControlReply::stall();
          configured = s.value == AKT_USB_CONFIG_VALUE;
          return {};
        case kGetConfiguration: return {0, {std::uint8_t(configured ? AKT_USB_CONFIG_VALUE : 0)}};
        case kGetStatus:
          if (recipient == kRecipientEndpoint) return {0, {std::uint8_t(halted ? 1 : 0), 0}};
          return {0, {0, 0}};
        case kClearFeature:
          if (recipient == kRecipientEndpoint && s.value == 0) {  // ENDPOINT_HALT
            halted = false;  // a wedged device stalls again at its next report
            return {};
          }
          return ControlReply::stall();
        case kSetFeature:
          if (recipient == kRecipientEndpoint && s.value == 0) {
            halted = true;
            return {};
          }
          return ControlReply::stall();
        case kGetInterface: return {0, {0}};
        case kSetInterface: return s.value == 0 ? ControlReply{} : ControlReply::stall();
        default: return ControlReply::stall();
      }
    }
    if (type == kTypeClass && recipient == kRecipientInterface) {
      switch (s.request) {
        case kHidSetIdle: return {};  // reports go at the firmware's rate regardless
        case kHidGetIdle: return {0, {0}};
        case kHidGetReport:
        case kHidSetReport: return feature(s, data);
        default: return ControlReply::stall();
      }
    }
    return ControlReply::stall();
  }

  // The firmware's main loop. A microcontroller polls its core continuously; under
  // qemu's TCG a thread that sleeps wakes milliseconds late, so this one yields the CPU
  // between polls instead (another runnable thread, the appliance's, runs first) and
  // sleeps only while the next report is far off.
  void run() {
    while (running) {
      std::int32_t wait_us = 0;
      bool nobody_reads = false;
      {
        const std::lock_guard lock(mutex);
        akt_tracker_poll(&firmware);
        flush();  // an IN token may have come while the slot was full
        wait_us = std::int32_t(firmware.next_due_us - akt_host_now_us(&clock));
        nobody_reads = slot_full && !halted && monotonic_ns() - last_in_ns > 50'000'000;
      }
      // No IN transfer for 50 ms: nobody reads (no hidraw client, so usbhid queues none),
      // and spinning would only slow the guest's other processes.
      if (nobody_reads) {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      } else if (wait_us > 3000) {
        std::this_thread::sleep_for(std::chrono::microseconds(wait_us - 2000));
      } else {
        sched_yield();
      }
    }
  }
};

UsbTracker::UsbTracker(Motion motion, UsbTrackerOptions options) : impl_(std::make_unique<Impl>()) {
  impl_->motion = std::move(motion);
  impl_->options = std::move(options);
  power_cycle();
}

UsbTracker::~UsbTracker() { power_off(); }

void UsbTracker::power_cycle() {
  power_off();
  const std::lock_guard lock(impl_->mutex);
  akt_host_clock_init(&impl_->clock, 0);
  const akt_hal hal{impl_.get(), Impl::hal_now, Impl::hal_sensors, Impl::hal_send};
  akt_tracker_init(&impl_->firmware, &hal, impl_->options.serial.c_str(), impl_->options.rate_hz);
  impl_->configured = false;
  impl_->halted = false;
  impl_->slot_full = false;
  impl_->delivered = 0;
  impl_->malformed_turn = 0;
  impl_->refused_log.clear();
}

void UsbTracker::power_on(Server& server) {
  power_off();
  {
    const std::lock_guard lock(impl_->mutex);
    impl_->server = &server;
  }
  impl_->running = true;
  impl_->loop = std::thread([this] { impl_->run(); });
}

void UsbTracker::power_off() {
  impl_->running = false;
  if (impl_->loop.joinable()) impl_->loop.join();
  const std::lock_guard lock(impl_->mutex);
  impl_->server = nullptr;
}

ControlReply UsbTracker::control(const SetupPacket& setup, std::span<const std::uint8_t> out_data) {
  return impl_->control(setup, out_data);
}

void UsbTracker::in_token(Server&, std::uint8_t ep) {
  if (ep != (AKT_USB_IN_ENDPOINT & 0x0F)) return;
  const std::lock_guard lock(impl_->mutex);
  impl_->flush();
}

std::int32_t UsbTracker::out(std::uint8_t, std::span<const std::uint8_t>) { return -EPIPE; }  // no OUT endpoint

std::vector<std::uint16_t> UsbTracker::refused_sequences() const {
  const std::lock_guard lock(impl_->mutex);
  return impl_->refused_log;
}

std::int64_t UsbTracker::clock_origin_ns() const {
  const std::lock_guard lock(impl_->mutex);
  return impl_->clock.origin_ns;
}

UsbTrackerCounters UsbTracker::counters() const {
  const std::lock_guard lock(impl_->mutex);
  return {impl_->firmware.counters.reports_sent, impl_->firmware.counters.reports_missed,
          impl_->firmware.counters.sends_refused, impl_->delivered};
}

}  // namespace arkiosk::hil::usbip
