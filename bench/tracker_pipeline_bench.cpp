// The whole tracker path at 1 kHz: emulated firmware -> umockdev -> real hidapi ->
// parser -> clock mapping -> pose history. Prints reports per second and the latency
// from a sample's true time to its arrival in the history, p50/p99, over repeated runs.
// Run under umockdev's preload:  umockdev-wrapper build/default/bench/tracker_pipeline_bench
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <thread>
#include <vector>

#include "arkiosk/hil/motions.hpp"
#include "arkiosk/hil/tracker_emulator.hpp"
#include "arkiosk/tracker/stream.hpp"

int main(int argc, char** argv) {
  using namespace arkiosk;
  const int runs = argc > 1 ? std::atoi(argv[1]) : 5;
  const double seconds = 3.0;
  std::vector<double> rates, p50s, p99s, losses;
  for (int run = 0; run < runs; ++run) {
    hil::EmulatorOptions options;
    options.queue_reports = 1000;
    auto emulator = hil::TrackerEmulator::start(hil::motion_from(hil::pivot_demo), options);
    if (!emulator) {
      std::fprintf(stderr, "%s\n", emulator.error().message.c_str());
      return 1;
    }
    const std::int64_t origin = (*emulator)->clock_origin_ns();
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
  std::printf("median of %d runs of %.0f s at 1 kHz: %.1f reports/s, report-to-history latency "
              "p50 %.3f ms, p99 %.3f ms, lost %.0f\n",
              runs, seconds, median(rates), median(p50s), median(p99s), median(losses));
  return 0;
}
