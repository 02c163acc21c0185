// Hardware in the loop without the hardware: the real hidapi and libudev against the
// emulated tracker (the real firmware core behind umockdev). Run under umockdev-wrapper.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>
#include <mutex>
#include <numbers>
#include <optional>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "arkiosk/hil/motions.hpp"
#include "arkiosk/hil/tracker_emulator.hpp"
#include "arkiosk/tracker/hid_tracker.hpp"
#include "arkiosk/tracker/stream.hpp"

namespace arkiosk {
namespace {

using namespace std::chrono_literals;

using tracker::Receiver;

// The scripted motion: hil::pivot_demo (the camera circles, the object stands
// still, the pointer pivots about a fixed tip point), at device time t.
hil::ReceiverPoses truth_at(double t) { return hil::pivot_demo(t); }

std::unique_ptr<hil::TrackerEmulator> start_emulator(hil::EmulatorOptions options = {}) {
  auto emulator = hil::TrackerEmulator::start(hil::motion_from(hil::pivot_demo), std::move(options));
  EXPECT_TRUE(emulator) << emulator.error().message;
  return emulator ? std::move(*emulator) : nullptr;
}

tracker::StreamOptions at_1khz() {
  tracker::StreamOptions options;
  options.rate_hz = 1000;
  return options;
}

template <class Predicate>
bool wait_for(Predicate done, std::chrono::milliseconds limit) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  while (!done()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(1ms);
  }
  return true;
}

TEST(TrackerHil, EnumeratesAndHandshakesThroughTheRealHidapi) {
  hil::EmulatorOptions options;
  options.serial = "AKT-HIL-0000007";
  auto emulator = start_emulator(options);
  ASSERT_TRUE(emulator);
  const auto found = tracker::list_trackers();
  ASSERT_TRUE(found) << found.error().message;
  ASSERT_EQ(found->size(), 1u);
  EXPECT_EQ(found->front().serial, "AKT-HIL-0000007");
  EXPECT_EQ(found->front().product, "arkiosk 6D tracker");
  EXPECT_EQ(found->front().path, "/dev/hidraw0");

  auto device = tracker::HidTracker::open("AKT-HIL-0000007");
  ASSERT_TRUE(device) << device.error().message;
  EXPECT_EQ((*device)->info().serial, "AKT-HIL-0000007");
  EXPECT_EQ((*device)->info().protocol_version, AKT_PROTOCOL_VERSION);
  ASSERT_TRUE((*device)->set_rate(250));
  const auto refused = (*device)->set_rate(5000);
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().message.find("outside what AKT-HIL-0000007 supports"),
            std::string::npos);
  const auto absent = tracker::HidTracker::open("NO-SUCH-SERIAL");
  ASSERT_FALSE(absent);
  EXPECT_NE(absent.error().message.find("attached: AKT-HIL-0000007 at /dev/hidraw0"),
            std::string::npos)
      << absent.error().message;
}

TEST(TrackerHil, AWrongProtocolVersionIsRefusedNamingBothVersions) {
  hil::EmulatorOptions options;
  options.protocol_version = 7;
  auto emulator = start_emulator(options);
  ASSERT_TRUE(emulator);
  const auto device = tracker::HidTracker::open();
  ASSERT_FALSE(device);
  EXPECT_EQ(device.error().code, Errc::version);
  EXPECT_NE(device.error().message.find("speaks protocol version 7; this arkiosk speaks version 1"),
            std::string::npos)
      << device.error().message;
}

// Five seconds of device time at 1 kHz through the real hidapi, with the kernel's own
// hidraw queue of 64 reports. What is asserted holds however slowly this machine reads:
// every pose that arrives is the scripted one, nothing malformed arrives, and every
// report that did not arrive is one the queue dropped because the reader was late, so
// none goes missing unaccounted. How fast the path reads (reports a second, latency,
// losses) depends on the machine and is measured by bench/tracker_pipeline_bench.
TEST(TrackerHil, EveryReportReadIsTheScriptedPoseAndEveryLossIsAQueueOverflow) {
  auto emulator = start_emulator();  // queue_reports: 64, as the kernel's hidraw
  ASSERT_TRUE(emulator);
  std::mutex mutex;
  std::vector<tracker::PoseReport> received;
  received.reserve(8000);
  tracker::TrackerStream stream(at_1khz(),
                                [&](const tracker::PoseReport& r, TimeNs, TimeNs) {
                                  const std::lock_guard lock(mutex);
                                  received.push_back(r);
                                });
  // Counted by the device's clock, not the host's: a stalled reader delays reports,
  // and a window in host time would miscount them.
  const auto last_device_us = [&]() -> std::optional<std::uint64_t> {
    const std::lock_guard lock(mutex);
    if (received.empty()) return std::nullopt;
    return received.back().device_time_us;
  };
  ASSERT_TRUE(wait_for([&] { return last_device_us().has_value(); }, 10000ms))
      << "no report arrived: " << stream.stats().status;
  std::uint64_t first_us = 0;
  {
    const std::lock_guard lock(mutex);
    first_us = received.front().device_time_us;
  }
  ASSERT_TRUE(wait_for([&] { return *last_device_us() >= first_us + 5'000'000; }, 60000ms))
      << "the device's 5 s never arrived: " << stream.stats().status;
  stream.stop();
  const auto stats = stream.stats();
  const auto emulated = emulator->counters();
  std::printf("5 s of device time at 1 kHz: %zu reports read, %llu lost, %llu overflowed in the "
              "64-report queue, %llu slots missed by the emulated firmware\n",
              received.size(), (unsigned long long)stats.lost, (unsigned long long)emulated.overflowed,
              (unsigned long long)emulated.missed_slots);
  // Every loss is an overflow of the queue, and every overflow the reader saw as a gap
  // in the sequence, save those after its last read (the queue's count is read later).
  EXPECT_LE(stats.lost, emulated.overflowed);
  for (auto f : stats.faults) EXPECT_EQ(f, 0u);
  // Device times only rise, and what arrived plus what was counted lost is every
  // sequence number from the first report read to the last (16 bits, so unwrapped).
  const std::lock_guard lock(mutex);
  ASSERT_GE(received.size(), 2u);
  std::uint64_t span_reports = 1;
  for (std::size_t i = 1; i < received.size(); ++i) {
    ASSERT_GT(received[i].device_time_us, received[i - 1].device_time_us) << "report " << i;
    span_reports += std::uint16_t(received[i].sequence - received[i - 1].sequence);
  }
  EXPECT_EQ(received.size() + stats.lost, span_reports)
      << "read " << received.size() << " and counted " << stats.lost << " lost of the " << span_reports
      << " sequence numbers between the first and the last read";

  // Every pose matches the script at its device time within the wire's resolution:
  // half a 10 um count per axis, and the rounding of a Q14 quaternion.
  double worst_position = 0, worst_angle = 0;
  for (const auto& r : received) {
    const hil::ReceiverPoses truth = truth_at(r.device_time_us * 1e-6);
    const Transform* expected[3] = {&truth.camera, &truth.object, &truth.pointer};
    for (int i = 0; i < 3; ++i) {
      const Transform& got = r.receivers[i].T_tracker_receiver;
      EXPECT_TRUE(r.receivers[i].valid);
      worst_position = std::max(
          worst_position, (got.translation() - expected[i]->translation()).cwiseAbs().maxCoeff());
      worst_angle = std::max(worst_angle,
                             angle_between(Quat(got.linear()), Quat(expected[i]->linear())));
    }
    EXPECT_EQ(r.pointer_button, std::fmod(r.device_time_us * 1e-6, 1.0) < 0.5);
  }
  std::printf("worst pose error over %zu reports: %.2f um, %.2e rad\n", received.size(),
              worst_position * 1e6, worst_angle);
  EXPECT_LE(worst_position, 5.0e-6 + 1e-12);
  EXPECT_LT(worst_angle, 1.5e-4);
}

TEST(TrackerHil, UnplugIsNoticedAndStreamingResumesAfterReplugWithNoStalePose) {
  auto emulator = start_emulator();
  ASSERT_TRUE(emulator);
  tracker::TrackerStream stream(at_1khz());
  ASSERT_TRUE(wait_for([&] { return stream.stats().reports > 200; }, 3000ms));

  emulator->unplug();
  const auto unplugged_at = std::chrono::steady_clock::now();
  ASSERT_TRUE(wait_for([&] { return !stream.stats().connected; }, 500ms))
      << "the unplug was not noticed";
  const auto noticed_ms = std::chrono::duration<double, std::milli>(
                              std::chrono::steady_clock::now() - unplugged_at)
                              .count();
  EXPECT_EQ(stream.stats().disconnects, 1u);
  EXPECT_NE(stream.stats().disconnect_reason.find("stopped answering: No such device"),
            std::string::npos)
      << stream.stats().disconnect_reason;
  // Nothing from before the unplug is served as fresh.
  for (auto r : {Receiver::camera, Receiver::object, Receiver::pointer})
    EXPECT_FALSE(stream.history(r).latest(monotonic_ns(), 1'000'000'000));

  std::this_thread::sleep_for(700ms);  // long enough for the retry backoff to grow
  const auto before = stream.stats().reports;
  const TimeNs replugged_ns = monotonic_ns();
  emulator->replug();
  const auto replugged_at = std::chrono::steady_clock::now();
  ASSERT_TRUE(wait_for([&] { return stream.stats().reports > before; }, 2000ms))
      << stream.stats().status;
  const auto resumed_ms = std::chrono::duration<double, std::milli>(
                              std::chrono::steady_clock::now() - replugged_at)
                              .count();
  std::printf("unplug noticed after %.1f ms; streaming resumed %.1f ms after replug\n",
              noticed_ms, resumed_ms);
  EXPECT_LT(resumed_ms, 500.0);
  EXPECT_EQ(stream.stats().connects, 2u);
  const auto newest = stream.history(Receiver::pointer).latest(monotonic_ns(), 1'000'000'000);
  ASSERT_TRUE(newest);
  EXPECT_GE(newest->received_ns, replugged_ns);  // it is a pose from after the replug
}

TEST(TrackerHil, CorruptedTruncatedAndDroppedReportsAreCountedAndStreamingGoesOn) {
  hil::EmulatorOptions options;
  // Deeper than the kernel's 64: what is under test is that each injected fault is
  // counted, and a faulty report the queue dropped would never reach the driver.
  options.queue_reports = 1000;
  auto emulator = start_emulator(options);
  ASSERT_TRUE(emulator);
  tracker::TrackerStream stream(at_1khz());
  ASSERT_TRUE(wait_for([&] { return stream.stats().reports > 100; }, 3000ms));
  emulator->corrupt_next(10);
  emulator->truncate_next(5);
  emulator->drop_next(7);
  // Waits, not sleeps: these VMs stall the emulator's socket for up to ~150 ms at times.
  ASSERT_TRUE(wait_for([&] {
    const auto s = stream.stats();
    return s.faults[std::size_t(tracker::ReportFault::crc)] >= 10 &&
           s.faults[std::size_t(tracker::ReportFault::length)] >= 5;
  }, 3000ms));
  std::this_thread::sleep_for(100ms);  // the dropped ones show as a gap once streaming resumes
  const auto before = stream.stats().reports;
  EXPECT_TRUE(wait_for([&] { return stream.stats().reports > before + 50; }, 3000ms))
      << "streaming stopped after the faults";
  EXPECT_TRUE(stream.stats().connected);
  stream.stop();
  const auto stats = stream.stats();
  const auto overflowed = emulator->counters().overflowed;  // read last: it may hold drops after the last read
  EXPECT_EQ(stats.faults[std::size_t(tracker::ReportFault::crc)], 10u);
  EXPECT_EQ(stats.faults[std::size_t(tracker::ReportFault::length)], 5u);
  // Dropped reports show as a gap in the sequence; corrupted and truncated ones were
  // rejected, so they leave gaps too: 7 + 10 + 5, and any overflow of the queue.
  EXPECT_GE(stats.lost, 22u);
  EXPECT_LE(stats.lost, 22u + overflowed);
}

// A device whose crystal runs 500 ppm fast: 0.5 ms per second of error if the host
// trusted its clock's rate. What holds however late this machine reads: no report is
// mapped to a time before it was sampled (delays are never negative) or after it was
// read. How closely the mapping follows the truth depends on the host's delays and is
// measured by bench/tracker_pipeline_bench; the mapping's arithmetic is
// clock_sync_test's, against exact delays.
TEST(TrackerHil, DeviceTimesOfADriftingClockMapBetweenSampleAndRead) {
  hil::EmulatorOptions options;
  options.drift_ppm = 500;
  auto emulator = start_emulator(options);
  ASSERT_TRUE(emulator);
  const std::int64_t origin = emulator->clock_origin_ns();
  std::mutex mutex;
  std::size_t mapped = 0, before_sample = 0, after_read = 0;
  double worst_early_ms = 0, worst_late_ms = 0;
  tracker::TrackerStream stream(at_1khz(), [&](const tracker::PoseReport& r, TimeNs t, TimeNs read) {
    // The sample's true host time: device time undone by the drift.
    const double truth = double(origin) + r.device_time_us * 1000.0 / (1.0 + 500e-6);
    const std::lock_guard lock(mutex);
    ++mapped;
    // 50 us: the wire's device clock counts whole microseconds, the truth does not.
    if (double(t) < truth - 50e3) {
      ++before_sample;
      worst_early_ms = std::max(worst_early_ms, (truth - double(t)) * 1e-6);
    }
    if (t > read) {
      ++after_read;
      worst_late_ms = std::max(worst_late_ms, double(t - read) * 1e-6);
    }
  });
  ASSERT_TRUE(wait_for([&] {
    const std::lock_guard lock(mutex);
    return mapped >= 4000;
  }, 60000ms)) << stream.stats().status;
  stream.stop();
  const std::lock_guard lock(mutex);
  std::printf("500 ppm drift: %zu reports mapped\n", mapped);
  EXPECT_EQ(before_sample, 0u) << "mapped up to " << worst_early_ms << " ms before the sample was taken";
  EXPECT_EQ(after_read, 0u) << "mapped up to " << worst_late_ms << " ms after the report was read";
}

}  // namespace
}  // namespace arkiosk
