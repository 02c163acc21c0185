// The real-time loop's period jitter at 1 kHz: the PeriodicThread (absolute sleeps,
// SCHED_FIFO and mlockall when permitted) next to a naive baseline (sleep_for one period
// at normal priority), idle and with the other core loaded by stress-ng (or, without it,
// a busy thread). Prints p50/p99/max of |period - 1 ms|; never passes or fails on time.
// usage: rt_bench [SECONDS]   (default 5 per run)
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <csignal>
#include <string>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>
#include <vector>

#include "arkiosk/core/periodic_thread.hpp"

namespace {

using namespace arkiosk;

void print(const char* what, const JitterStats& j, const std::string& how) {
  std::printf("  %-34s p50 %7.1f us  p99 %8.1f us  max %8.1f us  (%llu periods, %llu overruns) %s\n", what, j.p50_us,
              j.p99_us, j.max_us, (unsigned long long)j.periods, (unsigned long long)j.overruns, how.c_str());
}

JitterStats run_periodic(double seconds, bool realtime, std::string* how) {
  PeriodicOptions o;
  o.realtime = realtime;
  auto t = PeriodicThread::start(o, [](TimeNs) {});
  if (!t) {
    std::fprintf(stderr, "%s\n", t.error().message.c_str());
    std::exit(1);
  }
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  (*t)->stop();
  *how = (*t)->scheduling();
  return (*t)->jitter();
}

// The naive loop: sleep one period, relative, at normal priority.
JitterStats run_baseline(double seconds) {
  std::vector<double> off_us;
  off_us.reserve(static_cast<std::size_t>(seconds * 1100));
  TimeNs last = monotonic_ns();
  const TimeNs end = last + s_to_ns(seconds);
  JitterStats j;
  while (last < end) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
    const TimeNs now = monotonic_ns();
    const TimeNs period = now - last;
    off_us.push_back(std::abs(static_cast<double>(period - 1'000'000)) * 1e-3);
    j.overruns += period >= 2'000'000;
    last = now;
  }
  std::sort(off_us.begin(), off_us.end());
  j.periods = off_us.size();
  j.p50_us = off_us[off_us.size() / 2];
  j.p99_us = off_us[off_us.size() * 99 / 100];
  j.max_us = off_us.back();
  return j;
}

// Loads one core for `seconds`: stress-ng when installed, else a busy child process.
pid_t load_one_core(double seconds, std::string* what) {
  const bool have_stress = std::system("command -v stress-ng >/dev/null 2>&1") == 0;
  const pid_t child = ::fork();
  if (child == 0) {
    if (have_stress) {
      const std::string t = std::to_string(static_cast<int>(seconds) + 2) + "s";
      ::execlp("stress-ng", "stress-ng", "--cpu", "1", "--timeout", t.c_str(), "--quiet", static_cast<char*>(nullptr));
    }
    volatile unsigned long x = 0;
    for (;;) x = x + 1;  // busy until killed
  }
  *what = have_stress ? "stress-ng --cpu 1" : "a busy process (stress-ng is not installed)";
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // let it start
  return child;
}

}  // namespace

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::atof(argv[1]) : 5.0;
  std::printf("1 kHz loop, %.0f s per run, %u CPUs; |period - 1 ms|:\n", seconds, std::thread::hardware_concurrency());
  std::string how;
  const JitterStats idle = run_periodic(seconds, true, &how);
  print("idle: PeriodicThread", idle, how);
  const JitterStats idle_base = run_baseline(seconds);
  print("idle: baseline sleep_for", idle_base, "normal priority");
  std::string load;
  pid_t stress = load_one_core(2 * seconds + 1, &load);
  const JitterStats loaded = run_periodic(seconds, true, &how);
  print(("loaded (" + load + "): PeriodicThread").c_str(), loaded, how);
  const JitterStats loaded_base = run_baseline(seconds);
  print("loaded: baseline sleep_for", loaded_base, "normal priority");
  ::kill(stress, SIGTERM);  // stress-ng stops its workers on SIGTERM; the busy process just ends
  ::waitpid(stress, nullptr, 0);
  std::printf("ratio p99 PeriodicThread/baseline: idle %.2f, loaded %.2f\n", idle.p99_us / idle_base.p99_us,
              loaded.p99_us / loaded_base.p99_us);
  return 0;
}
