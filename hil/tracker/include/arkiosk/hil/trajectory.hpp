#pragma once
// Scripted motions for the emulated tracker, from a versioned JSON file:
//
// {
//   "format": "arkiosk-trajectory", "version": 1, "about": "...",   (about: optional, for people)
//   "camera":  {"type": "keyframes", "keys": [{"t": 0, "position": [x, y, z],
//                                              "quaternion": [w, x, y, z]}, ...]},
//   "object":  {"type": "static", "position": [...], "quaternion": [...]},
//   "pointer": {"type": "pivot", "tip": [x, y, z], "tip_offset": [x, y, z],
//               "amplitude_deg": 30, "period_s": 4, "noise_mm": 0.2, "noise_deg": 0.05},
//   "button":  [[t_from, t_to], ...]           (pointer button held in these intervals)
// }
//
// Positions in metres, times in seconds, in the tracker's frame. A pivot keeps the
// receiver's tip_offset point on the tip while the pointer swings (the motion of
// pointer-tip calibration); its noise is reproducible (seeded by the sample time).
#include <filesystem>
#include <string_view>
#include <vector>

#include "arkiosk/core/error.hpp"
#include "arkiosk/hil/motions.hpp"

namespace arkiosk::hil {

inline constexpr int kTrajectoryVersion = 1;

struct Keyframe {
  double t = 0;
  Transform pose = Transform::Identity();
};

struct ReceiverMotion {
  enum class Type { static_pose, keyframes, pivot } type = Type::static_pose;
  std::vector<Keyframe> keys;  // static: one key
  Vec3 tip = Vec3::Zero(), tip_offset = Vec3::Zero();
  double amplitude_rad = 0, period_s = 1, noise_m = 0, noise_rad = 0;
};

struct Trajectory {
  ReceiverMotion camera, object, pointer;
  std::vector<std::pair<double, double>> button;
  ReceiverPoses at(double t_s) const;
};

// The pure parser; source names the input in messages.
Result<Trajectory> parse_trajectory(std::string_view json_text, std::string_view source);
Result<Trajectory> load_trajectory(const std::filesystem::path& path);

// The CLOCK_MONOTONIC time (ns) at which a trajectory's t = 0 falls, as arkiosk-emulate
// passes it to its command: a second player of the same trajectory in that process (the
// test emulation's in-process tracker) keeps to it, so the emulated camera and tracker
// show one motion on one clock.
inline constexpr const char* kTrajectoryOriginEnv = "ARKIOSK_TRAJECTORY_ORIGIN_NS";

// The pose of one receiver at time t.
Transform evaluate(const ReceiverMotion& motion, double t_s, unsigned noise_stream);

}  // namespace arkiosk::hil
