#include "arkiosk/core/time.hpp"

#include <ctime>

namespace arkiosk {
namespace {
TimeNs read_clock(clockid_t clock) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return static_cast<TimeNs>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}
}  // namespace

TimeNs monotonic_ns() { return read_clock(CLOCK_MONOTONIC); }
TimeNs wall_clock_ns() { return read_clock(CLOCK_REALTIME); }

}  // namespace arkiosk
