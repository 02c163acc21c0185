#include "arkiosk/calib/pivot.hpp"


#include <cmath>
#include <cstdio>

#include <Eigen/Dense>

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

}  // namespace

std::string_view to_string(PivotVerdict v) {
  switch (v) {
    case PivotVerdict::ok: return "ok";
    case PivotVerdict::too_few_poses: return "too few poses";
    case PivotVerdict::not_enough_rotation: return "not enough rotation";
    case PivotVerdict::error_too_high: return "error too high";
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

  // Robust mode: drop poses beyond reject_sigma times the RMS residual and solve again,
  // until nothing changes, keeping more than 8 poses (as PLUS does).
  for (int round = 0; options.robust && round < 50; ++round) {
    double sum2 = 0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < poses.size(); ++i) {
      if (!r.inlier[i]) continue;
      sum2 += std::pow(residual(poses[i], *s), 2);
      ++n;
    }
    const double limit = options.reject_sigma * std::sqrt(sum2 / double(n));
    std::vector<bool> next = r.inlier;
    std::size_t kept = 0;
    for (std::size_t i = 0; i < poses.size(); ++i) {
      next[i] = r.inlier[i] && residual(poses[i], *s) <= limit;
      kept += next[i];
    }
    if (next == r.inlier || kept <= 8) break;
    auto again = solve(poses, next);
    if (!again) break;
    r.inlier = next;
    s = again;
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
