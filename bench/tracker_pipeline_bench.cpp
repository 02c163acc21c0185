// The whole tracker path at 1 kHz: emulated firmware -> umockdev -> real hidapi ->
// parser -> clock mapping -> pose history. Prints reports per second and the latency
// from a sample's true time to its arrival in the history, p50/p99, and the reports lost
// to the kernel's 64-report hidraw queue, over repeated runs; then, from a device whose
// crystal runs 500 ppm fast, the median error of the mapped host time in the 2nd and the
// 4th second (uncorrected, the drift would add 1 ms between them). These were the timing
// bounds of tests/hil/tracker_hil_test.cpp; they depend on the machine, so they are
// printed here, not judged there.
// Run under umockdev's preload:
//   umockdev-wrapper build/default/bench/tracker_pipeline_bench [RUNS [QUEUE_REPORTS]]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

#include "arkiosk/hil/motions.hpp"
#include "arkiosk/hil/tracker_emulator.hpp"
#include "arkiosk/tracker/stream.hpp"

namespace {
using namespace arkiosk;

// The emulated tracker pivoting its pointer; the bench ends if it does not start.
std::unique_ptr<hil::TrackerEmulator> pivoting_tracker(const hil::EmulatorOptions& options) {
  auto emulator = hil::TrackerEmulator::start(hil::motion_from(hil::pivot_demo), options);
  if (!emulator) {
    std::fprintf(stderr, "%s\n", emulator.error().message.c_str());
    std::exit(1);
  }
  return std::move(*emulator);
}

// The median error of the mapped host time in the 2nd and the 4th second of a stream
// from a device whose crystal runs 500 ppm fast.
int drift_run(std::size_t queue) {
  hil::EmulatorOptions options;
  options.drift_ppm = 500;
  options.queue_reports = queue;
  const auto emulator = pivoting_tracker(options);
  const std::int64_t origin = emulator->clock_origin_ns();
  std::mutex mutex;
  std::vector<std::pair<std::uint32_t, double>> error_ms;  // (device time us, mapped-time error)
  tracker::StreamOptions stream_options;
  stream_options.rate_hz = 1000;
  tracker::TrackerStream stream(stream_options, [&](const tracker::PoseReport& r, TimeNs t, TimeNs) {
    const double truth = double(origin) + r.device_time_us * 1000.0 / (1.0 + 500e-6);
    const std::lock_guard lock(mutex);
    error_ms.emplace_back(r.device_time_us, (double(t) - truth) * 1e-6);
  });
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  for (;;) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    const std::lock_guard lock(mutex);
    if ((!error_ms.empty() && error_ms.back().first - error_ms.front().first > 4'000'000) ||
        std::chrono::steady_clock::now() > deadline)
      break;
  }
  stream.stop();
  const std::lock_guard lock(mutex);
  if (error_ms.empty() || error_ms.back().first - error_ms.front().first < 3'000'000) {
    std::printf("500 ppm drift: under 3 s of device time in 20 s, not measured\n");
    return 0;
  }
  // The median error over one second of device time, from FROM_US after the first report.
  const auto median_of = [&](std::uint32_t from_us) {
    std::vector<double> v;
    for (const auto& [device_us, e] : error_ms)
      if (device_us - error_ms.front().first >= from_us && device_us - error_ms.front().first < from_us + 1'000'000)
        v.push_back(e);
    if (v.empty()) return 0.0;
    std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  const std::uint32_t last_from = error_ms.back().first - error_ms.front().first - 1'000'000;
  std::printf("500 ppm drift: median mapped-time error %.3f ms in the 2nd second of device time, %.3f ms in "
              "the last (%zu reports); uncorrected it would grow by 0.5 ms a second\n",
              median_of(1'000'000), median_of(last_from), error_ms.size());
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  const int runs = argc > 1 ? std::atoi(argv[1]) : 5;
  const std::size_t queue = argc > 2 ? std::size_t(std::atoi(argv[2])) : 64;  // the kernel's hidraw queue
  const double seconds = 3.0;
  std::vector<double> rates, p50s, p99s, losses;
  for (int run = 0; run < runs; ++run) {
    hil::EmulatorOptions options;
    options.queue_reports = queue;
    const auto emulator = pivoting_tracker(options);
    const std::int64_t origin = emulator->clock_origin_ns();
    std::mutex mutex;
    std::vector<double> latency_ms;
    latency_ms.reserve(10000);
    bool counting = false;
    tracker::TrackerStream stream({}, [&](const tracker::PoseReport& r, TimeNs, TimeNs read) {
      const std::lock_guard lock(mutex);
      if (counting) latency_ms.push_back(double(read - (origin + r.device_time_us * 1000LL)) * 1e-6);
    });
    while (stream.stats().reports < 100) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    const auto before = stream.stats();
    { const std::lock_guard lock(mutex); counting = true; }
    std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
    { const std::lock_guard lock(mutex); counting = false; }
    const auto after = stream.stats();
    const std::lock_guard lock(mutex);
    std::sort(latency_ms.begin(), latency_ms.end());
    const auto q = [&](double f) { return latency_ms[std::size_t(f * double(latency_ms.size() - 1))]; };
    rates.push_back(double(after.reports - before.reports) / seconds);
    p50s.push_back(q(0.5));
    p99s.push_back(q(0.99));
    losses.push_back(double(after.lost - before.lost));
    std::printf("run %d: %.1f reports/s, latency p50 %.3f ms, p99 %.3f ms, lost %.0f\n", run + 1,
                rates.back(), p50s.back(), p99s.back(), losses.back());
  }
  const auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  std::printf("median of %d runs of %.0f s at 1 kHz, %zu-report queue: %.1f reports/s, report-to-history "
              "latency p50 %.3f ms, p99 %.3f ms, lost %.0f\n",
              runs, seconds, queue, median(rates), median(p50s), median(p99s), median(losses));
  return drift_run(queue);
}
