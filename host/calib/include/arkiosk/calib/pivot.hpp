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

// Robust mode (`robust`): a high-breakdown fit that survives a bad recording (a tracker
// glitch, a slipping tip) of up to half its poses. Least median of squares over random
// triples of poses (three are the fewest that fix the tip) finds the fit most poses
// agree on; its median residual gives the tracker's noise (the per-axis sigma for which
// that is the median 3-D residual), and poses within `inlier_sigmas` of it (or of
// `noise_m`, if larger) are the inliers. Ceres refines the tip and the pivot on them
// under a Cauchy loss of that scale, and the noise and the inliers are taken again from
// the refined fit; the answer is the least-squares fit on those, and the gates below
// judge it. When more than half
// the poses miss the best fit by more than `max_rms_m`, no fit is taken: the verdict is
// mostly_bad.
struct PivotOptions {
  bool robust = false;
  double inlier_sigmas = 4.03;    // robust: the inlier gate (chi(3)'s 99.9 % point: 1 good pose in 1000 left out)
  double noise_m = 0.0;           // robust: the tracker's stated per-axis position noise (0: unknown)
  std::size_t samples = 300;      // robust: random triples tried (at 50 % outliers, 1 - 0.875^300: certain)
  unsigned seed = 1;              // robust: the draws' seed, so a recording always gives one answer
  std::size_t min_poses = 10;     // fewer is "too few poses"
  double min_spread_deg = 15.0;   // less orientation spread is "not enough rotation"
  double max_rms_m = 0.002;       // a larger RMS residual is "error too high"
};

enum class PivotVerdict { ok, too_few_poses, not_enough_rotation, error_too_high, mostly_bad };
std::string_view to_string(PivotVerdict v);

struct PivotResult {
  Vec3 tip_in_receiver = Vec3::Zero();   // t_tip, metres, the receiver's frame
  Vec3 pivot_in_tracker = Vec3::Zero();  // p_pivot, metres, the tracker's frame
  double rms_m = 0, mean_m = 0, max_m = 0;  // per-pose 3-D residual over the inliers
  std::size_t inliers = 0, total = 0;
  std::vector<bool> inlier;              // per pose
  std::vector<std::size_t> outliers;     // robust: the poses left out, by index
  double scale_m = 0;                    // robust: the per-axis noise the recording shows
  double spread_deg = 0;                 // largest angle of any pose from the mean rotation
  PivotVerdict verdict = PivotVerdict::ok;
  std::string message;                   // the verdict for people, with the figures
};

// Poses are T_tracker_receiver of the pointer's receiver. Fails (numeric) only when the
// system cannot be solved at all; quality problems come back as a verdict.
Result<PivotResult> calibrate_pivot(std::span<const Transform> poses, const PivotOptions& options = {});

}  // namespace arkiosk::calib
