#include "arkiosk/calib/pivot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <random>

#include <Eigen/Dense>
#include <ceres/ceres.h>

#include "arkiosk/calib/tracker_chain.hpp"

namespace arkiosk::calib {
namespace {

struct Solution {
  Vec3 tip, pivot;
};

// Least squares over the selected poses; fails when the rotations leave it singular.
Result<Solution> solve(std::span<const Transform> poses, const std::vector<bool>& use) {
  std::size_t n = 0;
  for (bool u : use) n += u;
  Eigen::MatrixXd a(3 * n, 6);
  Eigen::VectorXd b(3 * n);
  std::size_t row = 0;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    if (!use[i]) continue;
    a.block<3, 3>(3 * row, 0) = poses[i].linear();
    a.block<3, 3>(3 * row, 3) = -Mat3::Identity();
    b.segment<3>(3 * row) = -poses[i].translation();
    ++row;
  }
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(a);
  if (qr.rank() < 6) {
    return fail(Errc::numeric, "pivot calibration: the poses do not determine the tip (rank " +
                                   std::to_string(qr.rank()) + " of 6); rotate the pointer more");
  }
  const Eigen::VectorXd x = qr.solve(b);
  return Solution{x.head<3>(), x.tail<3>()};
}

double residual(const Transform& pose, const Solution& s) {
  return (pose.linear() * s.tip + pose.translation() - s.pivot).norm();
}

// The largest angle of any used pose from their mean rotation.
double spread_deg(std::span<const Transform> poses, const std::vector<bool>& use) {
  std::vector<Quat> rotations;
  for (std::size_t i = 0; i < poses.size(); ++i)
    if (use[i]) rotations.emplace_back(poses[i].linear());
  return mean_rotation(rotations).spread_deg;
}

std::string mm(double m) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f mm", m * 1e3);
  return b;
}

// Least median of squares: the fit through a random triple of poses whose median squared
// residual over all poses is least, and that median.
struct MedianFit {
  Solution s;
  double median_r2 = 0;
};

std::optional<MedianFit> least_median_fit(std::span<const Transform> poses, const PivotOptions& options) {
  const std::size_t n = poses.size();
  std::mt19937 rng(options.seed);
  std::uniform_int_distribution<std::size_t> pick(0, n - 1);
  std::vector<double> r2(n);
  std::optional<MedianFit> best;
  Eigen::Matrix<double, 9, 6> a;
  Eigen::Matrix<double, 9, 1> b;
  for (std::size_t k = 0; k < options.samples; ++k) {
    std::size_t idx[3] = {pick(rng), pick(rng), pick(rng)};
    if (idx[0] == idx[1] || idx[0] == idx[2] || idx[1] == idx[2]) continue;
    for (int j = 0; j < 3; ++j) {
      a.block<3, 3>(3 * j, 0) = poses[idx[j]].linear();
      a.block<3, 3>(3 * j, 3) = -Mat3::Identity();
      b.segment<3>(3 * j) = -poses[idx[j]].translation();
    }
    const Eigen::ColPivHouseholderQR<Eigen::Matrix<double, 9, 6>> qr(a);
    if (qr.rank() < 6) continue;  // the three turned about one axis: no tip from them
    const Eigen::Matrix<double, 6, 1> x = qr.solve(b);
    const Solution s{x.head<3>(), x.tail<3>()};
    // A fit whose residuals reach the best median at n - n/2 poses cannot beat it: stop
    // there (most draws hold a bad pose, and end after a few dozen).
    const double bound = best ? best->median_r2 : std::numeric_limits<double>::infinity();
    std::size_t at_or_above = 0;
    bool beaten = false;
    for (std::size_t i = 0; i < n && !beaten; ++i) {
      r2[i] = (poses[i].linear() * s.tip + poses[i].translation() - s.pivot).squaredNorm();
      beaten = r2[i] >= bound && ++at_or_above >= n - n / 2;
    }
    if (beaten) continue;
    std::nth_element(r2.begin(), r2.begin() + static_cast<std::ptrdiff_t>(n / 2), r2.end());
    const double median = r2[n / 2];
    if (!best || median < best->median_r2) best = MedianFit{s, median};
  }
  return best;
}

// R_i t_tip + t_i - p_pivot for one pose: the pivot's residual, linear in both.
struct PivotCost {
  Mat3 R;
  Vec3 t;
  template <typename T>
  bool operator()(const T* tip, const T* pivot, T* out) const {
    for (int r = 0; r < 3; ++r)
      out[r] = T(R(r, 0)) * tip[0] + T(R(r, 1)) * tip[1] + T(R(r, 2)) * tip[2] + T(t[r]) - pivot[r];
    return true;
  }
};

Solution refine(std::span<const Transform> poses, const std::vector<bool>& use, const Solution& start, double scale_m) {
  double tip[3] = {start.tip.x(), start.tip.y(), start.tip.z()};
  double pivot[3] = {start.pivot.x(), start.pivot.y(), start.pivot.z()};
  ceres::Problem problem;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    if (!use[i]) continue;
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PivotCost, 3, 3, 3>(
                                 new PivotCost{poses[i].linear(), poses[i].translation()}),
                             new ceres::CauchyLoss(scale_m), tip, pivot);
  }
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = 20;
  options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  return {Vec3(tip[0], tip[1], tip[2]), Vec3(pivot[0], pivot[1], pivot[2])};
}

// The per-axis noise a fit's residuals imply, from their median (a high-breakdown
// scale: up to half the poses may be anywhere): a 3-D residual of Gaussian noise sigma a
// side has the chi(3) distribution, whose median is 1.5382 sigma; with Rousseeuw's
// small-sample factor 1 + 5 / (n - p), p = 6 unknowns.
double robust_scale(double median_m, std::size_t n) {
  return (1.0 + 5.0 / static_cast<double>(n - 6)) * median_m / 1.5382;
}

double median_residual(std::span<const Transform> poses, const Solution& s) {
  std::vector<double> r(poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) r[i] = residual(poses[i], s);
  std::nth_element(r.begin(), r.begin() + static_cast<std::ptrdiff_t>(r.size() / 2), r.end());
  return r[r.size() / 2];
}

// The robust fit (PivotOptions), its inliers in r.inlier; none: the recording is mostly bad.
std::optional<Solution> robust_fit(std::span<const Transform> poses, const PivotOptions& options, PivotResult& r) {
  const std::size_t n = poses.size();
  const auto fit = least_median_fit(poses, options);
  if (!fit) return std::nullopt;
  const double median_m = std::sqrt(fit->median_r2);
  if (median_m > options.max_rms_m) {
    r.verdict = PivotVerdict::mostly_bad;
    r.message = "the recording is mostly bad: more than half of its " + std::to_string(n) +
                " poses miss the best tip by over " + mm(options.max_rms_m) + " (the median by " + mm(median_m) +
                "), as when the tracker glitched or the tip slipped out of the divot; record the pivot again";
    return std::nullopt;
  }
  // Twice: the scale of three poses' fit, then of the refined fit's (nearer the noise).
  Solution s = fit->s;
  r.scale_m = robust_scale(median_m, n);
  double gate = 0;
  for (int round = 0; round < 2; ++round) {
    if (round > 0) r.scale_m = robust_scale(median_residual(poses, s), n);
    gate = options.inlier_sigmas * std::max(r.scale_m, options.noise_m);
    for (std::size_t i = 0; i < n; ++i) r.inlier[i] = residual(poses[i], s) <= gate;
    s = refine(poses, r.inlier, s, std::max(r.scale_m, 1e-6));
  }
  for (std::size_t i = 0; i < n; ++i) r.inlier[i] = residual(poses[i], s) <= gate;
  r.outliers.clear();
  for (std::size_t i = 0; i < n; ++i)
    if (!r.inlier[i]) r.outliers.push_back(i);
  // On the poses that agree, the noise is the tracker's: plain least squares weighs them
  // as it should, where the robust loss would discount their tails too.
  if (auto plain = solve(poses, r.inlier)) return *plain;
  return s;
}

}  // namespace

std::string_view to_string(PivotVerdict v) {
  switch (v) {
    case PivotVerdict::ok: return "ok";
    case PivotVerdict::too_few_poses: return "too few poses";
    case PivotVerdict::not_enough_rotation: return "not enough rotation";
    case PivotVerdict::error_too_high: return "error too high";
    case PivotVerdict::mostly_bad: return "mostly bad";
  }
  return "unknown";
}

Result<PivotResult> calibrate_pivot(std::span<const Transform> poses, const PivotOptions& options) {
  PivotResult r;
  r.total = poses.size();
  r.inlier.assign(poses.size(), true);
  if (poses.size() < std::max<std::size_t>(options.min_poses, 3)) {
    r.verdict = PivotVerdict::too_few_poses;
    r.message = "too few poses: " + std::to_string(poses.size()) + " recorded, " +
                std::to_string(options.min_poses) + " needed";
    return r;
  }
  r.spread_deg = spread_deg(poses, r.inlier);
  if (r.spread_deg < options.min_spread_deg) {
    char b[160];
    std::snprintf(b, sizeof b, "not enough rotation: the pointer turned %.1f degrees, %.0f needed",
                  r.spread_deg, options.min_spread_deg);
    r.verdict = PivotVerdict::not_enough_rotation;
    r.message = b;
    return r;
  }
  auto s = solve(poses, r.inlier);
  if (!s) return tl::unexpected(s.error());
  if (options.robust) {
    const auto fit = robust_fit(poses, options, r);
    if (!fit) {
      if (r.verdict != PivotVerdict::mostly_bad) {  // no triple of poses fixed a tip
        return fail(Errc::numeric, "pivot calibration: no three poses determine the tip; rotate the pointer more");
      }
      r.inlier.assign(poses.size(), false);
      return r;
    }
    *s = *fit;
  }

  r.tip_in_receiver = s->tip;
  r.pivot_in_tracker = s->pivot;
  double sum = 0, sum2 = 0;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    if (!r.inlier[i]) continue;
    const double e = residual(poses[i], *s);
    sum += e;
    sum2 += e * e;
    r.max_m = std::max(r.max_m, e);
    ++r.inliers;
  }
  r.mean_m = sum / double(r.inliers);
  r.rms_m = std::sqrt(sum2 / double(r.inliers));
  r.spread_deg = spread_deg(poses, r.inlier);
  if (options.robust && r.inliers < options.min_poses) {
    r.verdict = PivotVerdict::too_few_poses;
    r.message = "too few poses agree: " + std::to_string(r.inliers) + " of " + std::to_string(r.total) + ", " +
                std::to_string(options.min_poses) + " needed";
    return r;
  }
  if (options.robust && r.spread_deg < options.min_spread_deg) {
    char b[200];
    std::snprintf(b, sizeof b, "not enough rotation: the %zu poses that agree turned %.1f degrees, %.0f needed",
                  r.inliers, r.spread_deg, options.min_spread_deg);
    r.verdict = PivotVerdict::not_enough_rotation;
    r.message = b;
    return r;
  }
  if (r.rms_m > options.max_rms_m) {
    r.verdict = PivotVerdict::error_too_high;
    r.message = "error too high: RMS " + mm(r.rms_m) + " (at most " + mm(options.max_rms_m) +
                "); hold the tip still in the divot";
  } else {
    r.message = "ok: RMS " + mm(r.rms_m) + ", " + std::to_string(r.inliers) + "/" +
                std::to_string(r.total) + " poses kept";
  }
  return r;
}

}  // namespace arkiosk::calib
