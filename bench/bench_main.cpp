// Runs every benchmark with repetitions and prints, after Google Benchmark's table, the
// median of each and its ratio to the baseline of its pair. A pair is two benchmarks
// named "<what>/arkiosk" and "<what>/baseline".
#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <string>
#include <vector>

namespace {

class MedianCollector : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& run : runs) {
      if (run.run_type == Run::RT_Aggregate && run.aggregate_name == "median")
        medians_[run.run_name.function_name] = {run.GetAdjustedRealTime(),
                                                benchmark::GetTimeUnitString(run.time_unit)};
    }
  }

  void Finalize() override {
    ConsoleReporter::Finalize();
    std::printf("\nmedian real time per iteration, and ratio arkiosk/baseline:\n");
    for (const auto& [name, median] : medians_) {
      std::printf("  %-40s %10.1f %-2s", name.c_str(), median.value, median.unit);
      const auto slash = name.rfind("/arkiosk");
      if (slash != std::string::npos) {
        const auto base = medians_.find(name.substr(0, slash) + "/baseline");
        if (base != medians_.end()) std::printf("   ratio %.2f", median.value / base->second.value);
      }
      std::printf("\n");
    }
  }

 private:
  struct Median {
    double value;
    const char* unit;
  };
  std::map<std::string, Median> medians_;
};

}  // namespace

int main(int argc, char** argv) {
  std::vector<char*> args(argv, argv + argc);
  std::string repetitions = "--benchmark_repetitions=7";
  std::string time_unit = "--benchmark_time_unit=us";
  args.insert(args.begin() + 1, {repetitions.data(), time_unit.data()});
  int count = static_cast<int>(args.size());
  benchmark::Initialize(&count, args.data());
  if (benchmark::ReportUnrecognizedArguments(count, args.data())) return 2;
  MedianCollector reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}
