#pragma once
// Point-based rigid registration, the paper's Eq. 3: landmarks known in a model's frame
// and measured in the world (touched with the pointer) give T_world_model, such that
// p_world = R p_model + t. Umeyama's closed form (rigid: no scale), then an optional
// Ceres refinement (with a robust loss, it discounts one bad touch).
//
// Robust mode (`robust`) names and leaves out wrong landmarks (a wrong pairing, a touch
// off its mark), up to N/2 - 2 of N: 1 of 6 or 7, 2 of 8 or 9, 3 of 10 or 11, 4 of 12
// or 13 (fewer where more than `max_sets` ways of choosing them would have to be tried).
// A landmark is judged against the fit of the others kept: its distance from where they
// put it, over the spread that their own residuals and Fitzpatrick's TRE at it imply, is
// F(3, 3m - 6)-distributed when it is good (m: the others), and it fails beyond the
// (1 - `outlier_p`) quantile. The fewest landmarks are left out such that all those kept
// pass and all those left out fail (every choice is tried, so one wrong landmark cannot
// hide another); the FRE, FLE and TRE are those of the landmarks kept. With fewer than 6
// landmarks nothing can be told apart (the message says so); when no choice agrees, the
// verdict is landmarks_disagree.
//
// Quality: the fiducial registration error (FRE, the RMS residual) and, since a low FRE
// proves little on its own, the target registration error (TRE) expected at points of
// interest, from Fitzpatrick, West & Maurer (1998):
//   TRE^2(r) ~ FLE^2 / N * (1 + 1/3 * sum_k d_k^2 / f_k^2)
// with d_k the target's distance from the landmarks' k-th principal axis, f_k the
// landmarks' RMS distance from it, and FLE^2 estimated as FRE^2 * N / (N - 2).
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "arkiosk/core/error.hpp"
#include "arkiosk/core/transform.hpp"

namespace arkiosk::calib {

struct PointRegistrationOptions {
  bool refine = true;              // Ceres after the closed form
  double robust_loss_m = 0.0;      // > 0: a Huber loss of this scale in the refinement
  double max_fre_m = 0.005;        // a larger FRE fails: "error too high"
  double collinear_ratio = 0.01;   // 2nd / 1st principal extent below this: collinear
  double duplicate_m = 1e-6;       // landmarks closer than this are the same landmark
  bool robust = false;
  double outlier_p = 0.001;        // robust: the chance a good landmark is left out
  double disagree_p = 0.0001;      // robust: the chance a good set is called landmarks_disagree
  double noise_m = 1e-5;           // robust: the least per-axis noise assumed (a tracker's stated noise)
  std::size_t max_sets = 2000;     // robust: the most ways of leaving landmarks out tried
};

enum class RegistrationVerdict { ok, error_too_high, landmarks_disagree };
std::string_view to_string(RegistrationVerdict v);

struct TargetError {
  Vec3 target_model = Vec3::Zero();
  Vec3 target_world = Vec3::Zero();
  double tre_m = 0;  // expected RMS error at the target
};

struct PointRegistration {
  Transform T_world_model = Transform::Identity();
  double fre_m = 0;                // over the landmarks kept
  std::vector<double> residual_m;  // per landmark, |T p_model - p_world| (the left out too)
  double fle_m = 0;                // the localisation error the FRE implies
  std::vector<std::size_t> outliers;  // robust: the landmarks left out, by index (from 0)
  std::size_t max_left_out = 0;    // robust: how many could have been (0: too few to tell)
  std::vector<TargetError> targets;
  RegistrationVerdict verdict = RegistrationVerdict::ok;
  std::string message;
};

// Fails (invalid_argument) on mismatched counts, fewer than 3 landmarks, non-finite
// values, a repeated landmark, or a (nearly) collinear set, naming which.
Result<PointRegistration> register_points(std::span<const Vec3> model, std::span<const Vec3> world,
                                          std::span<const Vec3> targets_model = {},
                                          const PointRegistrationOptions& options = {});

// Fitzpatrick's expected TRE at `target` for landmarks `fiducials` localised with RMS
// error `fle_m` (both in one frame).
double expected_tre(std::span<const Vec3> fiducials, const Vec3& target, double fle_m);

}  // namespace arkiosk::calib
