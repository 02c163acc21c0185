#pragma once
// A thread that runs a function at a fixed period on CLOCK_MONOTONIC (absolute sleeps, so
// lateness never accumulates), for the real-time loop at the tracker's rate. It asks for
// SCHED_FIFO and locks memory (mlockall) when the system permits; otherwise it logs one
// warning and runs at normal priority. It measures its own period jitter: how far each
// period between two wake-ups is from the nominal one, in a fixed histogram, so that
// measuring allocates nothing and takes no lock.
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "arkiosk/core/error.hpp"
#include "arkiosk/core/time.hpp"

namespace arkiosk {

struct PeriodicOptions {
  TimeNs period_ns = 1'000'000;  // 1 kHz
  bool realtime = true;          // ask for SCHED_FIFO and mlockall
  int priority = 80;             // SCHED_FIFO priority, 1 to 99
  std::string name = "rt-loop";  // the thread's name (15 characters at most are kept)
};

struct JitterStats {
  std::uint64_t periods = 0;  // periods measured (wake-ups minus one)
  std::uint64_t overruns = 0; // periods at least twice the nominal one
  double p50_us = 0, p99_us = 0, max_us = 0;  // |period - nominal|
};

class PeriodicThread {
 public:
  // Calls tick(due_ns) once a period from a thread of its own, until stop(). The
  // function must not allocate, block or log: it runs in the real-time loop.
  static Result<std::unique_ptr<PeriodicThread>> start(const PeriodicOptions& options,
                                                       std::function<void(TimeNs due_ns)> tick);
  ~PeriodicThread();  // stops
  PeriodicThread(const PeriodicThread&) = delete;
  PeriodicThread& operator=(const PeriodicThread&) = delete;

  void stop();
  JitterStats jitter() const;
  // "SCHED_FIFO 80, memory locked", or why it runs at normal priority.
  std::string scheduling() const;

  struct State;  // in the source file

 private:
  PeriodicThread() = default;
  std::unique_ptr<State> state_;
};

}  // namespace arkiosk
