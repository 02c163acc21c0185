// The tracker driver's cost per report: the parser against its floor (the CRC alone),
// and packing. Run: build/default/bench/tracker_bench
#include <benchmark/benchmark.h>

#include <random>

#include "arkiosk/protocol/tracker.h"
#include "arkiosk/tracker/report.hpp"

namespace arkiosk {
namespace {

tracker::PoseReport sample_report() {
  tracker::PoseReport r;
  r.sequence = 42;
  r.device_time_us = 123456;
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-1, 1);
  for (auto& p : r.receivers) {
    p.valid = true;
    p.T_tracker_receiver = make_transform(Quat(u(rng), u(rng), u(rng), u(rng)).normalized(),
                                          Vec3(u(rng), u(rng), u(rng)));
  }
  return r;
}

void Parse_arkiosk(benchmark::State& state) {
  const auto bytes = tracker::pack_pose_report(sample_report());
  for (auto _ : state) benchmark::DoNotOptimize(tracker::parse_pose_report(bytes));
  state.SetItemsProcessed(state.iterations());
}

// The floor of any parse that checks integrity: the CRC over the report's bytes.
void Parse_baseline(benchmark::State& state) {
  const auto bytes = tracker::pack_pose_report(sample_report());
  for (auto _ : state) benchmark::DoNotOptimize(akt_crc16(bytes.data(), AKT_POSE_OFF_CRC));
  state.SetItemsProcessed(state.iterations());
}

void Pack(benchmark::State& state) {
  const auto report = sample_report();
  for (auto _ : state) benchmark::DoNotOptimize(tracker::pack_pose_report(report));
}

BENCHMARK(Parse_arkiosk)->Name("parse_pose_report/arkiosk");
BENCHMARK(Parse_baseline)->Name("parse_pose_report/baseline");
BENCHMARK(Pack)->Name("pack_pose_report");

}  // namespace
}  // namespace arkiosk
