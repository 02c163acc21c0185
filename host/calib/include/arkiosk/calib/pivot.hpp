#pragma once
// Pointer-tip (pivot) calibration, the paper's Eq. 2 in column-vector form: with the
// pointer's tip held on a fixed point while the pointer swings, every tracked pose
// (R_i, t_i) of the pointer's receiver satisfies  R_i t_tip + t_i = p_pivot.
// Stacking [R_i | -I] [t_tip; p_pivot] = -t_i gives a linear least-squares problem.
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "arkiosk/core/error.hpp"
#include "arkiosk/core/transform.hpp"

namespace arkiosk::calib {

struct PivotOptions {
  bool robust = false;            // iteratively drop poses beyond reject_sigma
  double reject_sigma = 3.0;
  std::size_t min_poses = 10;     // fewer is "too few poses"
  double min_spread_deg = 15.0;   // less orientation spread is "not enough rotation"
  double max_rms_m = 0.002;       // a larger RMS residual is "error too high"
};

enum class PivotVerdict { ok, too_few_poses, not_enough_rotation, error_too_high };
std::string_view to_string(PivotVerdict v);

struct PivotResult {
  Vec3 tip_in_receiver = Vec3::Zero();   // t_tip, metres, the receiver's frame
  Vec3 pivot_in_tracker = Vec3::Zero();  // p_pivot, metres, the tracker's frame
  double rms_m = 0, mean_m = 0, max_m = 0;  // per-pose 3-D residual over the inliers
  std::size_t inliers = 0, total = 0;
  std::vector<bool> inlier;              // per pose
  double spread_deg = 0;                 // largest angle of any pose from the mean rotation
  PivotVerdict verdict = PivotVerdict::ok;
  std::string message;                   // the verdict for people, with the figures
};

// Poses are T_tracker_receiver of the pointer's receiver. Fails (numeric) only when the
// system cannot be solved at all; quality problems come back as a verdict.
Result<PivotResult> calibrate_pivot(std::span<const Transform> poses, const PivotOptions& options = {});

}  // namespace arkiosk::calib
