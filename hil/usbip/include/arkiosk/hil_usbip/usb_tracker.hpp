#pragma once
// The tracker as a USB device for the USB/IP server: the firmware core (firmware/core,
// the same C as the Cortex-M0+ image) on its host port, behind the tracker's USB
// descriptors (firmware/core usb_descriptors.h). Like the MCU, it has a one-report
// buffer on its interrupt IN endpoint: a report goes when the host's IN transfer is
// queued, waits in the buffer when none is, and a report due while the buffer is still
// full is refused (the firmware counts it). Its own thread runs the firmware's loop.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "arkiosk/hil/tracker_emulator.hpp"  // Motion
#include "arkiosk/hil_usbip/usbip.hpp"

namespace arkiosk::hil::usbip {

enum class TrackerFault {
  none,
  stall,             // after 500 good reports its IN endpoint stalls for good (a wedged device)
  malformed,         // after 500 good reports every one is bad: CRC, quaternion, reserved bits by turns
  broken_descriptor, // its HID report descriptor ends inside its collection
};

struct UsbTrackerOptions {
  std::string serial = "AKT-USBIP-000001";
  std::uint16_t rate_hz = 1000;
  TrackerFault fault = TrackerFault::none;
};

struct UsbTrackerCounters {
  std::uint32_t reports_sent = 0;   // the firmware's counters (akt_counters)
  std::uint32_t reports_missed = 0;
  std::uint32_t sends_refused = 0;
  std::uint64_t delivered = 0;      // reports that completed an IN transfer
};

class UsbTracker final : public UsbDevice {
 public:
  UsbTracker(Motion motion, UsbTrackerOptions options);
  ~UsbTracker() override;  // stops the firmware's loop
  UsbTracker(const UsbTracker&) = delete;
  UsbTracker& operator=(const UsbTracker&) = delete;

  // A fresh power-on: a new clock origin, the sequence from 0, unconfigured. Done by
  // the constructor; call it again before each replug's attach, so the kernel's first
  // control requests already meet the fresh firmware.
  void power_cycle();
  // Starts its loop, which offers its reports to server (attached to it already).
  void power_on(Server& server);
  // Stops the loop (before the server goes away).
  void power_off();

  Speed speed() const override { return Speed::full; }
  ControlReply control(const SetupPacket& setup, std::span<const std::uint8_t> out_data) override;
  void in_token(Server& server, std::uint8_t ep) override;
  std::int32_t out(std::uint8_t ep, std::span<const std::uint8_t> data) override;

  UsbTrackerCounters counters() const;
  // The sequence numbers of the reports the firmware refused since power-on (the host
  // had no IN transfer queued): gaps the host sees that no link lost.
  std::vector<std::uint16_t> refused_sequences() const;
  // CLOCK_MONOTONIC ns at which the device clock read 0 (since the last power-on): a
  // report's device time plus this is the true time of its sample.
  std::int64_t clock_origin_ns() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace arkiosk::hil::usbip
