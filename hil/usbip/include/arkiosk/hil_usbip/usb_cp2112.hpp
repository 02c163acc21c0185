#pragma once
// A Silicon Labs CP2112 (USB-HID to SMBus and 8 GPIO lines, VID 10c4 PID ea90) as a USB
// device for the USB/IP server, so that the kernel's hid-cp2112 driver binds it and
// registers its gpiochip: the buttons then come through the kernel's gpiolib, as on a
// box whose buttons hang off such a bridge. Only what the driver asks for is answered
// (AN495, "CP2112 Interface Specification"): the feature reports for the version, the
// SMBus configuration, the lock byte and the GPIO configuration, get and set, over ep0.
// The driver has no interrupt for GPIO: it polls the levels (GET 0x03) about every
// 44 ms once a line's edge events are asked for, and makes edges from the changes.
//
// The lines' inputs are what the emulated buttons drive: set_input() from any thread.
#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "arkiosk/core/time.hpp"
#include "arkiosk/hil_usbip/usbip.hpp"

namespace arkiosk::hil::usbip {

inline constexpr std::uint16_t kCp2112Vendor = 0x10c4, kCp2112Product = 0xea90;
inline constexpr int kCp2112Lines = 8;

struct UsbCp2112Counters {
  std::uint64_t level_reads = 0;     // GET 0x03: the driver read the lines' levels
  std::uint64_t config_writes = 0;   // SET 0x02: the driver set the lines' directions
  std::uint64_t latch_writes = 0;    // SET 0x04: the driver drove output lines
  std::uint64_t refused = 0;         // requests the device stalled (unknown or malformed)
};

class UsbCp2112 final : public UsbDevice {
 public:
  UsbCp2112();
  ~UsbCp2112() override;

  // What an external circuit drives on each input line (1 high, 0 low). Every line
  // starts high: buttons to ground with pull-ups, none pressed.
  void set_input(int line, bool high);
  // The level the driver reads on a line now: the input for an input line, the latch
  // for an output.
  bool level(int line) const;
  // The times (CLOCK_MONOTONIC ns) of the level reads since the last call: the driver's
  // polling, as a test measures it.
  std::vector<TimeNs> take_level_reads();
  UsbCp2112Counters counters() const;

  Speed speed() const override { return Speed::full; }
  ControlReply control(const SetupPacket& setup, std::span<const std::uint8_t> out_data) override;
  void in_token(Server&, std::uint8_t) override {}  // SMBus transfers only: none asked for
  std::int32_t out(std::uint8_t ep, std::span<const std::uint8_t> data) override;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace arkiosk::hil::usbip
