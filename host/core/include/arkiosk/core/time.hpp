#pragma once
// Monotonic time in nanoseconds: every sample is stamped once, when it is read.
#include <cmath>
#include <cstdint>

namespace arkiosk {

using TimeNs = std::int64_t;

// CLOCK_MONOTONIC in nanoseconds.
TimeNs monotonic_ns();

// CLOCK_REALTIME in nanoseconds since the Unix epoch; for file metadata only.
TimeNs wall_clock_ns();

constexpr double ns_to_s(TimeNs t) { return static_cast<double>(t) * 1e-9; }
inline TimeNs s_to_ns(double s) { return std::llround(s * 1e9); }  // rounds to nearest

}  // namespace arkiosk
