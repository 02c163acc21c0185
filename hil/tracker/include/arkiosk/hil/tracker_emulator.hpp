#pragma once
// The emulated USB tracker: the real firmware core (firmware/core on its host port),
// presented through umockdev as a USB HID device, so that the REAL hidapi and libudev
// enumerate it, open /dev/hidraw0, exchange feature reports and read input reports.
//
// Two ways to use it. In-process (tests): the process runs under umockdev's preload
// (`umockdev-wrapper PROGRAM`) and talks to its own emulator. Serving another process
// (`arkiosk-emulate -- arkiosk ...`): this process has no preload and the client runs
// with LD_PRELOAD=libumockdev-preload.so.0 and UMOCKDEV_DIR=root_dir(). See
// ../shared/notes/hil-umockdev.md for the
// facts this rests on: the node is a FIFO (poll() is not intercepted), a read with
// nothing queued is held and completed later, and the queue empties on open.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "arkiosk/core/error.hpp"
#include "arkiosk/firmware/tracker.h"

namespace arkiosk::hil {

// What the sensors see at device time t (seconds since power on), in wire units.
using Motion = std::function<void(double t_s, akt_receiver_sample samples[AKT_RECEIVER_COUNT],
                                  std::uint8_t* buttons)>;

struct EmulatorOptions {
  std::string serial = "AKT-EMU-00000001";
  std::uint16_t rate_hz = 1000;
  std::uint16_t protocol_version = AKT_PROTOCOL_VERSION;  // another one tests the handshake
  std::int32_t drift_ppm = 0;                             // the device clock's error
  // Reports the emulated kernel holds for a reader that falls behind. The kernel's
  // hidraw queue holds 64 (HIDRAW_BUFFER_SIZE). The emulation's own path (umockdev's
  // socket round trip per read) stalls for 10-150 ms now and then on the 2-vCPU VMs
  // these tests run on, even with the CPUs idle, so a test of the driver's throughput
  // raises this to keep emulator stalls apart from driver losses.
  std::size_t queue_reports = 64;
  // In-process use needs this process under umockdev's preload; start() checks it.
  bool in_process = true;
};

struct EmulatorCounters {
  std::uint64_t generated = 0;    // reports the firmware produced while a client was open
  std::uint64_t delivered = 0;    // reports a client read
  std::uint64_t dropped = 0;      // dropped on purpose (drop_next)
  std::uint64_t corrupted = 0;    // corrupted on purpose (corrupt_next)
  std::uint64_t overflowed = 0;   // lost because the client did not read (queue of 64 full)
  std::uint64_t missed_slots = 0; // report slots the firmware's loop reached too late
};

class TrackerEmulator {
 public:
  static Result<std::unique_ptr<TrackerEmulator>> start(Motion motion,
                                                        EmulatorOptions options = {});
  ~TrackerEmulator();
  TrackerEmulator(const TrackerEmulator&) = delete;
  TrackerEmulator& operator=(const TrackerEmulator&) = delete;

  // The device vanishes: enumeration finds nothing, open fails, and a client's reads
  // and feature requests fail with ENODEV.
  void unplug();
  // It comes back freshly powered on: new clock origin, sequence from 0, new /dev node.
  void replug();
  // Faults on the next reports, one per report: first the dropped ones (lost in
  // transit), then the truncated ones (cut to 40 bytes), then the corrupted ones (one
  // bit flipped).
  void drop_next(unsigned n);
  void truncate_next(unsigned n);
  void corrupt_next(unsigned n);

  EmulatorCounters counters() const;
  // CLOCK_MONOTONIC ns at which the device's clock read 0 (drift 0): with it a
  // benchmark turns a report's device time into the true host time of its sample.
  std::int64_t clock_origin_ns() const;
  std::string root_dir() const;

  struct Impl;

 private:
  explicit TrackerEmulator(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace arkiosk::hil
