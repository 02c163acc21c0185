#include "arkiosk/calib/point_registration.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>

#include <ceres/ceres.h>
#include <Eigen/Geometry>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <unsupported/Eigen/SpecialFunctions>

#include "point_sets.hpp"

namespace arkiosk::calib {
namespace {

// | R p_model + t - p_world |, with R an Eigen quaternion (x y z w) on its manifold.
struct PointDistanceCost {
  Vec3 model, world;
  template <class T>
  bool operator()(const T* rotation, const T* translation, T* residual) const {
    const Eigen::Map<const Eigen::Quaternion<T>> q(rotation);
    const Eigen::Matrix<T, 3, 1> p =
        q * model.cast<T>() + Eigen::Map<const Eigen::Matrix<T, 3, 1>>(translation) - world.cast<T>();
    for (int i = 0; i < 3; ++i) residual[i] = p[i];
    return true;
  }
};

Transform refine(const Transform& start, std::span<const Vec3> model, std::span<const Vec3> world,
                 double robust_loss_m) {
  const Quat q0(start.linear());
  double q[4] = {q0.x(), q0.y(), q0.z(), q0.w()};
  double t[3] = {start.translation().x(), start.translation().y(), start.translation().z()};
  ceres::Problem problem;
  for (std::size_t i = 0; i < model.size(); ++i) {
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PointDistanceCost, 3, 4, 3>(
                                 new PointDistanceCost{model[i], world[i]}),
                             robust_loss_m > 0 ? new ceres::HuberLoss(robust_loss_m) : nullptr, q, t);
  }
  problem.SetManifold(q, new ceres::EigenQuaternionManifold);
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.function_tolerance = 1e-14;
  options.parameter_tolerance = 1e-14;
  options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  if (!summary.IsSolutionUsable()) return start;
  return make_transform(Quat(q[3], q[0], q[1], q[2]).normalized(), Vec3(t[0], t[1], t[2]));
}

Status check_landmarks(std::span<const Vec3> points, std::string_view what,
                       const PointRegistrationOptions& options) {
  if (auto ok = detail::check_finite(points, what); !ok) return ok;
  if (auto dup = detail::find_duplicate(points, options.duplicate_m)) {
    return fail(Errc::invalid_argument,
                fmt::format("{} landmarks {} and {} are the same point ({:.6g}, {:.6g}, {:.6g}); "
                            "each landmark must be a different place",
                            what, dup->first + 1, dup->second + 1, points[dup->first].x(),
                            points[dup->first].y(), points[dup->first].z()));
  }
  const Vec3 extent = detail::principal_extents(points);
  if (extent(1) < options.collinear_ratio * extent(0)) {
    return fail(Errc::invalid_argument,
                fmt::format("the {} landmarks are collinear (they spread {:.3g} mm off their "
                            "line): a rotation about that line is not determined; add a landmark "
                            "off the line",
                            what, 1e3 * extent(1)));
  }
  return {};
}


// Umeyama's rigid fit on the landmarks `use` names.
Transform fit(std::span<const Vec3> model, std::span<const Vec3> world, std::span<const std::size_t> use) {
  const auto m = static_cast<Eigen::Index>(use.size());
  Eigen::Matrix3Xd src(3, m), dst(3, m);
  for (Eigen::Index k = 0; k < m; ++k) {
    src.col(k) = model[use[static_cast<std::size_t>(k)]];
    dst.col(k) = world[use[static_cast<std::size_t>(k)]];
  }
  Transform T;
  T.matrix() = Eigen::umeyama(src, dst, /*with_scaling=*/false);
  return T;
}

std::vector<std::size_t> indices_of(const std::vector<bool>& kept) {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < kept.size(); ++i)
    if (kept[i]) out.push_back(i);
  return out;
}

// Where an increasing CDF on [0, inf) reaches `level`, by bisection.
template <class Cdf>
double quantile(const Cdf& cdf, double level) {
  double lo = 0, hi = 1;
  for (int k = 0; k < 200 && cdf(hi) < level; ++k) hi *= 2;
  for (int k = 0; k < 100; ++k) {
    const double mid = 0.5 * (lo + hi);
    (cdf(mid) < level ? lo : hi) = mid;
  }
  return hi;
}

// The (1 - p) quantile of F(3, nu): its CDF is I_{3x / (3x + nu)}(3/2, nu/2).
double f3_quantile(double p, double nu) {
  return quantile([nu](double x) { return Eigen::numext::betainc(1.5, nu / 2.0, 3.0 * x / (3.0 * x + nu)); }, 1.0 - p);
}

// The mean of a chi-squared(3) variable below its `kept_fraction` quantile q, over its
// whole mean: E[X | X <= q] / 3 = P(chi2(5) <= q) / kept_fraction.
double trimmed_mean_factor(double kept_fraction) {
  if (kept_fraction >= 1.0) return 1.0;
  const double q = quantile([](double x) { return Eigen::numext::igamma(1.5, x / 2); }, kept_fraction);
  return Eigen::numext::igamma(2.5, q / 2) / kept_fraction;
}

// How many landmarks of n robust mode may leave out: at least n/2 + 2 are kept (so the
// kept judge each other with a few to spare), and at most `max_sets` sets of the kept
// size are tried.
std::size_t most_left_out(std::size_t n, std::size_t max_sets) {
  if (n < 6) return 0;
  std::size_t k = 0, choose = 1;  // C(n, k)
  while (k < n / 2 - 2) {
    const std::size_t next = choose * (n - k) / (k + 1);
    if (next > max_sets) break;
    choose = next;
    ++k;
  }
  return k;
}

double squared_residual(std::span<const Vec3> model, std::span<const Vec3> world, std::span<const std::size_t> use) {
  const Transform T = fit(model, world, use);
  double sq = 0;
  for (std::size_t j : use) sq += (T * model[j] - world[j]).squaredNorm();
  return sq;
}

// Least trimmed squares: the `keep` landmarks whose own fit leaves the least squared
// residual (every such set is tried). Unless more than n - keep are wrong, one set holds
// none of them, and its residual (trimmed: the best `keep` of n) gives the noise.
std::vector<bool> least_trimmed_set(std::span<const Vec3> model, std::span<const Vec3> world, std::size_t keep,
                                    double& squared) {
  const std::size_t n = model.size();
  std::vector<bool> set(n, false), best;
  std::fill(set.begin() + static_cast<std::ptrdiff_t>(n - keep), set.end(), true);
  squared = std::numeric_limits<double>::infinity();
  do {
    const double sq = squared_residual(model, world, indices_of(set));
    if (sq < squared) {
      squared = sq;
      best = set;
    }
  } while (std::next_permutation(set.begin(), set.end()));
  return best;
}

// Landmark i's squared miss from the fit of the landmarks `use`, over FLE^2 + TRE^2 at
// it (FLE^2 = 3 sigma^2, Fitzpatrick's TRE from those landmarks), as a fraction of
// `gate` (> 1: it fails).
double miss_ratio(std::span<const Vec3> model, std::span<const Vec3> world, std::span<const std::size_t> use,
                  std::size_t i, double sigma, double gate) {
  const double fle = std::sqrt(3.0) * sigma;
  std::vector<Vec3> fiducials;
  for (std::size_t j : use) fiducials.push_back(model[j]);
  const double tre = expected_tre(fiducials, model[i], fle);
  const double miss2 = (fit(model, world, use) * model[i] - world[i]).squaredNorm();
  return miss2 / (fle * fle + tre * tre) / gate;
}

// Each landmark judged against the fit of the others in `set`.
std::vector<double> gate_ratios(std::span<const Vec3> model, std::span<const Vec3> world, const std::vector<bool>& set,
                                double sigma, double gate) {
  std::vector<double> ratio(model.size());
  for (std::size_t i = 0; i < model.size(); ++i) {
    std::vector<bool> others = set;
    others[i] = false;
    ratio[i] = miss_ratio(model, world, indices_of(others), i, sigma, gate);
  }
  return ratio;
}

// Whether the landmarks of `set` agree among themselves: each judged with the noise the
// others' own fit shows (so no sigma that wrong landmarks inflated can hide one), first
// against all the others, then with each other landmark left out in turn too (so two
// wrong ones cannot vouch for each other). The worst miss ratio, each test against
// F(3, 3m - 6)'s quantile at its share of p (half to each kind, split over the tests).
double worst_disagreement(std::span<const Vec3> model, std::span<const Vec3> world, const std::vector<bool>& set,
                          const PointRegistrationOptions& options) {
  const std::vector<std::size_t> members = indices_of(set);
  const auto k = static_cast<double>(members.size());
  // Against the k - 1 others, and against k - 2 of them: one dof and one gate for each.
  const double dof_one = 3.0 * (k - 1) - 6.0, dof_pair = 3.0 * (k - 2) - 6.0;
  const double gate_one = f3_quantile(options.disagree_p / 2 / k, dof_one);
  const double gate_pair = f3_quantile(options.disagree_p / 2 / (k * (k - 1)), dof_pair);
  double worst = 0;
  const auto judge = [&](std::size_t i, const std::vector<bool>& others, double dof, double gate) {
    const std::vector<std::size_t> use = indices_of(others);
    const double sigma = std::max(std::sqrt(squared_residual(model, world, use) / dof), options.noise_m);
    worst = std::max(worst, miss_ratio(model, world, use, i, sigma, gate));
  };
  for (std::size_t i : members) {
    std::vector<bool> others = set;
    others[i] = false;
    judge(i, others, dof_one, gate_one);
    for (std::size_t j : members) {
      if (j == i) continue;
      others[j] = false;
      judge(i, others, dof_pair, gate_pair);
      others[j] = true;
    }
  }
  return worst;
}

// The landmarks to keep (robust mode), Rousseeuw's reweighted least trimmed squares: the
// least trimmed set of n - max_out gives the fit and the noise sigma (corrected for the
// trimming); a landmark whose miss from the others' fit is beyond the (1 - outlier_p)
// quantile of F(3, 3h - 6) (a good one's, sigma having that many degrees of freedom) is
// left out; again against those kept, until the set holds still. `disagree`: more than
// max_out failed, or the trimmed set's own landmarks do not agree among themselves.
std::vector<bool> robust_landmarks(std::span<const Vec3> model, std::span<const Vec3> world, std::size_t max_out,
                                   const PointRegistrationOptions& options, bool& disagree) {
  const std::size_t n = model.size(), keep = n - max_out;
  double squared = 0;
  const std::vector<bool> trimmed = least_trimmed_set(model, world, keep, squared);
  const double dof = 3.0 * static_cast<double>(keep) - 6.0;
  const double sigma = std::max(std::sqrt(squared / dof / trimmed_mean_factor(static_cast<double>(keep) / static_cast<double>(n))),
                                options.noise_m);
  const double gate = f3_quantile(options.outlier_p, dof);
  // More than max_out wrong: every trimmed set holds one. Then even the best misses the
  // quality gate, or its own landmarks do not agree (at the chance disagree_p for a good
  // set).
  disagree = std::sqrt(squared / static_cast<double>(keep)) > options.max_fre_m ||
             worst_disagreement(model, world, trimmed, options) > 1.0;
  std::vector<bool> set = trimmed;
  for (std::size_t round = 0; round < 2 * n; ++round) {
    const std::vector<double> ratio = gate_ratios(model, world, set, sigma, gate);
    std::vector<bool> next(n);
    for (std::size_t i = 0; i < n; ++i) next[i] = ratio[i] <= 1.0;
    if (indices_of(next).size() < 3 || next == set) break;
    set = std::move(next);
  }
  disagree = disagree || indices_of(set).size() < keep;
  return set;
}

std::string landmark_list(std::span<const std::size_t> which, std::span<const double> residual_m) {
  std::vector<std::string> parts;
  for (std::size_t i : which) parts.push_back(fmt::format("{} (off by {:.1f} mm)", i + 1, 1e3 * residual_m[i]));
  return fmt::format("landmark{} {}", which.size() > 1 ? "s" : "", fmt::join(parts, ", "));
}

}  // namespace

std::string_view to_string(RegistrationVerdict v) {
  switch (v) {
    case RegistrationVerdict::ok: return "ok";
    case RegistrationVerdict::error_too_high: return "error too high";
    case RegistrationVerdict::landmarks_disagree: return "landmarks disagree";
  }
  return "unknown";
}

double expected_tre(std::span<const Vec3> fiducials, const Vec3& target, double fle_m) {
  const detail::PrincipalFrame f = detail::principal_frame(fiducials);
  const Vec3 r = f.axes.transpose() * (target - f.centroid);
  const Vec3 var = f.extents.cwiseProduct(f.extents);  // mean squared coordinate per axis
  double sum = 0;
  for (int k = 0; k < 3; ++k) {
    const int a = (k + 1) % 3, b = (k + 2) % 3;
    const double d2 = r(a) * r(a) + r(b) * r(b);
    const double f2 = var(a) + var(b);
    sum += d2 / f2;
  }
  const double n = static_cast<double>(fiducials.size());
  return std::sqrt(fle_m * fle_m / n * (1.0 + sum / 3.0));
}

Result<PointRegistration> register_points(std::span<const Vec3> model, std::span<const Vec3> world,
                                          std::span<const Vec3> targets_model,
                                          const PointRegistrationOptions& options) {
  if (model.size() != world.size()) {
    return fail(Errc::invalid_argument,
                fmt::format("mismatched landmarks: the model has {} and the world {}; each model "
                            "landmark needs its measured world point, in the same order",
                            model.size(), world.size()));
  }
  if (model.size() < 3) {
    return fail(Errc::invalid_argument,
                fmt::format("too few landmarks: {} given, registration needs at least 3 "
                            "non-collinear pairs",
                            model.size()));
  }
  if (auto ok = check_landmarks(model, "model", options); !ok) return tl::unexpected(ok.error());
  if (auto ok = check_landmarks(world, "world", options); !ok) return tl::unexpected(ok.error());
  if (auto ok = detail::check_finite(targets_model, "target"); !ok) return tl::unexpected(ok.error());

  if (options.robust && !(options.outlier_p > 0 && options.outlier_p < 0.5)) {
    return fail(Errc::invalid_argument,
                fmt::format("robust registration: outlier_p {} must be more than 0 and less than 0.5", options.outlier_p));
  }
  if (options.robust && !(options.disagree_p > 0 && options.disagree_p < 0.5)) {
    return fail(Errc::invalid_argument,
                fmt::format("robust registration: disagree_p {} must be more than 0 and less than 0.5", options.disagree_p));
  }
  if (options.robust && !(options.noise_m > 0 && std::isfinite(options.noise_m))) {
    return fail(Errc::invalid_argument, "robust registration: noise_m must be a positive number of metres");
  }

  const std::size_t n = model.size();
  PointRegistration out;
  std::vector<bool> kept(n, true);
  bool disagree = false;
  out.max_left_out = options.robust ? most_left_out(n, options.max_sets) : 0;
  if (out.max_left_out > 0) kept = robust_landmarks(model, world, out.max_left_out, options, disagree);
  const std::vector<std::size_t> use = indices_of(kept);
  std::vector<Vec3> model_kept, world_kept;
  for (std::size_t i : use) {
    model_kept.push_back(model[i]);
    world_kept.push_back(world[i]);
  }
  out.T_world_model = fit(model, world, use);
  if (options.refine) out.T_world_model = refine(out.T_world_model, model_kept, world_kept, options.robust_loss_m);

  double sq = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double r = (out.T_world_model * model[i] - world[i]).norm();
    out.residual_m.push_back(r);
    if (kept[i]) sq += r * r;
    else out.outliers.push_back(i);
  }
  const double count = static_cast<double>(use.size());
  out.fre_m = std::sqrt(sq / count);
  out.fle_m = count > 2 ? out.fre_m * std::sqrt(count / (count - 2)) : out.fre_m;
  for (const Vec3& t : targets_model)
    out.targets.push_back({t, out.T_world_model * t, expected_tre(model_kept, t, out.fle_m)});

  std::string left_out;
  if (!out.outliers.empty()) left_out = "; left out " + landmark_list(out.outliers, out.residual_m);
  if (options.robust && n < 6) {
    left_out = fmt::format("; with {} landmarks a wrong one cannot be told apart (touch 6 or more to have "
                           "them checked)", n);
  }
  if (disagree) {
    out.verdict = RegistrationVerdict::landmarks_disagree;
    out.message = fmt::format("the landmarks disagree: no {} of the {} agree on one pose, so more than the {} that "
                              "can be left out are wrong{}; check that they were touched in the order asked, and "
                              "touch them again",
                              n - out.max_left_out, n, out.max_left_out,
                              out.outliers.empty() ? "" : " (worst: " + landmark_list(out.outliers, out.residual_m) + ")");
  } else if (out.fre_m > options.max_fre_m) {
    out.verdict = RegistrationVerdict::error_too_high;
    std::size_t worst = use.front();
    for (std::size_t i : use)
      if (out.residual_m[i] > out.residual_m[worst]) worst = i;
    out.message = fmt::format("error too high: FRE {:.3f} mm exceeds {:.3f} mm; landmark {} is off "
                              "by {:.3f} mm (a wrong pairing or a bad touch?){}",
                              1e3 * out.fre_m, 1e3 * options.max_fre_m, worst + 1,
                              1e3 * out.residual_m[worst], left_out);
  } else if (use.size() < n) {
    out.message = fmt::format("ok: FRE {:.3f} mm over {} of {} landmarks (implied FLE {:.3f} mm){}: a wrong "
                              "pairing or a bad touch",
                              1e3 * out.fre_m, use.size(), n, 1e3 * out.fle_m, left_out);
  } else {
    out.message = fmt::format("ok: FRE {:.3f} mm over {} landmarks (implied FLE {:.3f} mm){}",
                              1e3 * out.fre_m, n, 1e3 * out.fle_m, left_out);
  }
  return out;
}

}  // namespace arkiosk::calib
