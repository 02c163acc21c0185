#include "arkiosk/core/periodic_thread.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <thread>

#include "arkiosk/core/log.hpp"

namespace arkiosk {

namespace {
constexpr std::size_t kBuckets = 20'000;  // 1 us each: up to 20 ms; later ones go in the last
}

struct PeriodicThread::State {
  PeriodicOptions options;
  std::function<void(TimeNs)> tick;
  std::atomic<bool> stop{false};
  std::thread thread;
  std::string scheduling;  // written before the loop starts, read after start() returns
  // Written by the loop only; read from other threads, so relaxed atomics.
  std::array<std::atomic<std::uint32_t>, kBuckets> histogram{};
  std::atomic<std::uint64_t> periods{0}, overruns{0};
  std::atomic<std::int64_t> max_ns{0};

  void record(TimeNs period_ns) {
    const TimeNs off = period_ns > options.period_ns ? period_ns - options.period_ns : options.period_ns - period_ns;
    const auto bucket = std::min<std::size_t>(static_cast<std::size_t>(off / 1000), kBuckets - 1);
    histogram[bucket].fetch_add(1, std::memory_order_relaxed);
    periods.fetch_add(1, std::memory_order_relaxed);
    if (period_ns >= 2 * options.period_ns) overruns.fetch_add(1, std::memory_order_relaxed);
    if (off > max_ns.load(std::memory_order_relaxed)) max_ns.store(off, std::memory_order_relaxed);
  }
};

namespace {

// Asks for real-time scheduling for the calling thread; says what it got.
std::string become_realtime(const PeriodicOptions& o) {
  if (!o.realtime) return "normal priority (real-time not asked for)";
  sched_param param{};
  param.sched_priority = o.priority;
  if (const int rc = ::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &param); rc != 0) {
    return std::string("normal priority: SCHED_FIFO ") + std::to_string(o.priority) +
           " was refused: " + std::strerror(rc) + " (needs CAP_SYS_NICE or an RLIMIT_RTPRIO)";
  }
  std::string got = "SCHED_FIFO " + std::to_string(o.priority);
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  // A sanitizer reserves terabytes of shadow memory; locking every future mapping makes
  // the kernel fault it in and stalls the whole process for seconds. Test builds only.
  return got + ", memory not locked (a sanitizer build)";
#endif
  if (::mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    return got + ", memory not locked: mlockall: " + std::strerror(errno) + " (page faults may add jitter)";
  }
  return got + ", memory locked";
}

TimeNs add_ns(timespec& t, TimeNs ns) {
  const TimeNs total = static_cast<TimeNs>(t.tv_nsec) + ns;
  t.tv_sec += static_cast<time_t>(total / 1'000'000'000);
  t.tv_nsec = static_cast<long>(total % 1'000'000'000);
  return static_cast<TimeNs>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
}

}  // namespace

Result<std::unique_ptr<PeriodicThread>> PeriodicThread::start(const PeriodicOptions& options,
                                                              std::function<void(TimeNs)> tick) {
  if (options.period_ns < 10'000 || options.period_ns > 10'000'000'000) {
    return fail(Errc::invalid_argument, "periodic thread '" + options.name + "': the period must be 10 us to 10 s, not " +
                                            std::to_string(options.period_ns) + " ns");
  }
  if (options.realtime && (options.priority < 1 || options.priority > 99)) {
    return fail(Errc::invalid_argument, "periodic thread '" + options.name + "': SCHED_FIFO priority " +
                                            std::to_string(options.priority) + " is not 1 to 99");
  }
  if (!tick) return fail(Errc::invalid_argument, "periodic thread '" + options.name + "': no function to run");
  std::unique_ptr<PeriodicThread> p(new PeriodicThread);
  p->state_ = std::make_unique<State>();
  State* s = p->state_.get();
  s->options = options;
  s->tick = std::move(tick);
  std::atomic<bool> ready{false};
  s->thread = std::thread([s, &ready] {
    ::pthread_setname_np(::pthread_self(), s->options.name.substr(0, 15).c_str());
    s->scheduling = become_realtime(s->options);
    ready.store(true, std::memory_order_release);
    ready.notify_one();
    timespec next{};
    ::clock_gettime(CLOCK_MONOTONIC, &next);
    TimeNs due = add_ns(next, 0), last_wake = 0;
    while (!s->stop.load(std::memory_order_relaxed)) {
      due = add_ns(next, s->options.period_ns);
      while (::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr) == EINTR) {
      }
      const TimeNs woke = monotonic_ns();
      if (last_wake != 0) s->record(woke - last_wake);
      last_wake = woke;
      s->tick(due);
      // After an overrun, skip the periods already missed rather than running them late.
      if (monotonic_ns() - due > s->options.period_ns) {
        ::clock_gettime(CLOCK_MONOTONIC, &next);
      }
    }
  });
  ready.wait(false, std::memory_order_acquire);
  if (options.realtime && s->scheduling != "SCHED_FIFO " + std::to_string(options.priority) + ", memory locked") {
    logger("core")->warn("{}: {}", options.name, s->scheduling);
  }
  return p;
}

PeriodicThread::~PeriodicThread() { stop(); }

void PeriodicThread::stop() {
  if (!state_) return;
  state_->stop.store(true);
  if (state_->thread.joinable()) state_->thread.join();
}

JitterStats PeriodicThread::jitter() const {
  const State& s = *state_;
  JitterStats out;
  out.periods = s.periods.load(std::memory_order_relaxed);
  out.overruns = s.overruns.load(std::memory_order_relaxed);
  out.max_us = static_cast<double>(s.max_ns.load(std::memory_order_relaxed)) * 1e-3;
  std::uint64_t total = 0;
  std::array<std::uint32_t, kBuckets> counts{};
  for (std::size_t i = 0; i < kBuckets; ++i) total += counts[i] = s.histogram[i].load(std::memory_order_relaxed);
  const auto quantile = [&](double q) {
    const auto target = static_cast<std::uint64_t>(q * static_cast<double>(total));
    std::uint64_t seen = 0;
    for (std::size_t i = 0; i < kBuckets; ++i) {
      seen += counts[i];
      if (seen > target) return static_cast<double>(i) + 0.5;  // the bucket's middle, in us
    }
    return static_cast<double>(kBuckets);
  };
  if (total > 0) {
    out.p50_us = std::min(quantile(0.50), out.max_us);
    out.p99_us = std::min(quantile(0.99), out.max_us);
  }
  return out;
}

std::string PeriodicThread::scheduling() const { return state_->scheduling; }

}  // namespace arkiosk
