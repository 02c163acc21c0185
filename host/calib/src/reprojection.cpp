#include "reprojection.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include <ceres/ceres.h>

namespace arkiosk::calib::detail {
namespace {

// Parameter blocks: focal (fx, fy, or f alone with a fixed aspect), principal (cx, cy),
// distortion (k1 k2 p1 p2 k3), and per view an Eigen quaternion (x y z w) and translation.
template <int kFocal>
struct ReprojectionCost {
  Vec3 point;
  Vec2 pixel;
  double aspect;  // fy / fx when kFocal == 1

  template <class T>
  bool operator()(const T* focal, const T* principal, const T* distortion, const T* rotation,
                  const T* translation, T* residual) const {
    const Eigen::Map<const Eigen::Quaternion<T>> q(rotation);
    const Eigen::Matrix<T, 3, 1> p =
        q * point.cast<T>() + Eigen::Map<const Eigen::Matrix<T, 3, 1>>(translation);
    T xd, yd;
    apply_distortion(distortion, p[0] / p[2], p[1] / p[2], xd, yd);
    const T fx = focal[0];
    T fy;
    if constexpr (kFocal == 2) {
      fy = focal[1];
    } else {
      fy = focal[0] * T(aspect);
    }
    residual[0] = fx * xd + principal[0] - T(pixel.x());
    residual[1] = fy * yd + principal[1] - T(pixel.y());
    return true;
  }
};

struct PoseBlock {
  double q[4];  // Eigen coeffs order: x, y, z, w
  double t[3];
};

PoseBlock to_block(const Transform& T) {
  const Quat q(T.linear());
  return {{q.x(), q.y(), q.z(), q.w()}, {T.translation().x(), T.translation().y(), T.translation().z()}};
}

Transform from_block(const PoseBlock& b) {
  return make_transform(Quat(b.q[3], b.q[0], b.q[1], b.q[2]).normalized(), Vec3(b.t[0], b.t[1], b.t[2]));
}

std::vector<int> fixed_distortion_terms(int terms) {
  switch (terms) {
    case 2: return {2, 3, 4};
    case 3: return {2, 3};
    default: return {};
  }
}

}  // namespace

Vec2 predict_pixel(const Intrinsics& k, const Transform& T, const Vec3& point) {
  const Vec3 p = T * point;
  if (!(p.z() > 0)) return Vec2::Constant(std::numeric_limits<double>::quiet_NaN());
  const double c[5] = {k.distortion.k1, k.distortion.k2, k.distortion.p1, k.distortion.p2,
                       k.distortion.k3};
  double xd, yd;
  apply_distortion(c, p.x() / p.z(), p.y() / p.z(), xd, yd);
  return {k.fx * xd + k.cx, k.fy * yd + k.cy};
}

namespace {

// The solve's parameter blocks, which Ceres refines in place.
struct Blocks {
  bool one_focal = false;  // fx alone, fy = fx * aspect
  double aspect = 1;
  double focal[2] = {};
  double principal[2] = {};
  double distortion[5] = {};
  std::vector<PoseBlock> poses;
};

Blocks initial_blocks(const Intrinsics& k, const std::vector<Transform>& initial_poses, const RefineOptions& options) {
  Blocks b;
  b.one_focal = options.fix_aspect && !options.fix_intrinsics;
  b.aspect = k.fy / k.fx;
  b.focal[0] = k.fx;
  b.focal[1] = k.fy;
  b.principal[0] = k.cx;
  b.principal[1] = k.cy;
  const double d[5] = {k.distortion.k1, k.distortion.k2, k.distortion.p1, k.distortion.p2, k.distortion.k3};
  const bool zero = options.distortion_terms == 0 && !options.fix_intrinsics;
  for (int i = 0; i < 5; ++i) b.distortion[i] = zero ? 0.0 : d[i];
  b.poses.reserve(initial_poses.size());
  for (const Transform& T : initial_poses) b.poses.push_back(to_block(T));
  return b;
}

// One reprojection residual per observation; what is held fixed, held.
Status build_problem(ceres::Problem& problem, Blocks& b, std::span<const Observation> observations,
                     const RefineOptions& options) {
  for (const Observation& o : observations) {
    if (o.view >= b.poses.size()) {
      return fail(Errc::invalid_argument, "observation of view " + std::to_string(o.view) + " but only " +
                                              std::to_string(b.poses.size()) + " poses");
    }
    ceres::CostFunction* cost =
        b.one_focal ? static_cast<ceres::CostFunction*>(
                          new ceres::AutoDiffCostFunction<ReprojectionCost<1>, 2, 1, 2, 5, 4, 3>(
                              new ReprojectionCost<1>{o.point, o.pixel, b.aspect}))
                    : new ceres::AutoDiffCostFunction<ReprojectionCost<2>, 2, 2, 2, 5, 4, 3>(
                          new ReprojectionCost<2>{o.point, o.pixel, b.aspect});
    PoseBlock& pose = b.poses[o.view];
    problem.AddResidualBlock(cost, nullptr, b.focal, b.principal, b.distortion, pose.q, pose.t);
  }
  for (PoseBlock& pose : b.poses) {
    if (problem.HasParameterBlock(pose.q)) problem.SetManifold(pose.q, new ceres::EigenQuaternionManifold);
  }
  if (options.fix_intrinsics) {
    problem.SetParameterBlockConstant(b.focal);
    problem.SetParameterBlockConstant(b.principal);
    problem.SetParameterBlockConstant(b.distortion);
  } else if (options.distortion_terms == 0) {
    problem.SetParameterBlockConstant(b.distortion);
  } else if (auto fixed = fixed_distortion_terms(options.distortion_terms); !fixed.empty()) {
    problem.SetManifold(b.distortion, new ceres::SubsetManifold(5, fixed));
  }
  return {};
}

ceres::Solver::Options solver_options(std::size_t views, int max_iterations) {
  ceres::Solver::Options solver;
  solver.linear_solver_type = views > 1 ? ceres::DENSE_SCHUR : ceres::DENSE_QR;
  solver.max_num_iterations = max_iterations;
  solver.function_tolerance = 1e-12;
  solver.parameter_tolerance = 1e-12;
  solver.gradient_tolerance = 1e-14;
  solver.num_threads = 1;
  solver.logging_type = ceres::SILENT;
  return solver;
}

// The intrinsics' standard deviations: Ceres gives (J^T J)^-1, scaled by the residual
// variance, as OpenCV does. Left NaN where it cannot be computed.
void estimate_stddev(ceres::Problem& problem, Blocks& b, double final_cost, std::size_t observations,
                     const RefineOptions& options, Refined& out) {
  const int free_intrinsics = (b.one_focal ? 1 : 2) + 2 + options.distortion_terms;
  const double dof = 2.0 * static_cast<double>(observations) -
                     (free_intrinsics + 6.0 * static_cast<double>(b.poses.size()));
  ceres::Covariance::Options cov_options;
  cov_options.algorithm_type = ceres::DENSE_SVD;
  cov_options.null_space_rank = -1;
  cov_options.num_threads = 1;
  ceres::Covariance covariance(cov_options);
  std::vector<std::pair<const double*, const double*>> blocks = {{b.focal, b.focal}, {b.principal, b.principal}};
  if (options.distortion_terms > 0) blocks.emplace_back(b.distortion, b.distortion);
  if (!(dof > 0) || !covariance.Compute(blocks, &problem)) return;
  const double sigma2 = 2.0 * final_cost / dof;
  double cf[4] = {}, cp[4] = {}, cd[25] = {};
  covariance.GetCovarianceBlock(b.focal, b.focal, cf);
  covariance.GetCovarianceBlock(b.principal, b.principal, cp);
  const auto sd = [sigma2](double variance) { return std::sqrt(std::max(0.0, variance) * sigma2); };
  out.stddev.fx = sd(cf[0]);
  out.stddev.fy = b.one_focal ? out.stddev.fx * b.aspect : sd(cf[3]);
  out.stddev.cx = sd(cp[0]);
  out.stddev.cy = sd(cp[3]);
  if (options.distortion_terms > 0) {
    covariance.GetCovarianceBlock(b.distortion, b.distortion, cd);
    double* fields[5] = {&out.stddev.distortion.k1, &out.stddev.distortion.k2, &out.stddev.distortion.p1,
                         &out.stddev.distortion.p2, &out.stddev.distortion.k3};
    const auto fixed = fixed_distortion_terms(options.distortion_terms);
    for (int i = 0; i < 5; ++i) {
      if (std::find(fixed.begin(), fixed.end(), i) == fixed.end()) *fields[i] = sd(cd[i * 6]);
    }
  }
  out.stddev_known = true;
}

}  // namespace

Result<Refined> refine_reprojection(const Intrinsics& initial, std::vector<Transform> initial_poses,
                                    std::span<const Observation> observations,
                                    const RefineOptions& options) {
  if (options.distortion_terms != 0 && options.distortion_terms != 2 &&
      options.distortion_terms != 3 && options.distortion_terms != 5) {
    return fail(Errc::invalid_argument, "distortion terms must be 0, 2, 3 or 5, not " +
                                            std::to_string(options.distortion_terms));
  }
  Blocks b = initial_blocks(initial, initial_poses, options);
  ceres::Problem problem;
  if (auto ok = build_problem(problem, b, observations, options); !ok) return tl::unexpected(ok.error());
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options(b.poses.size(), options.max_iterations), &problem, &summary);
  if (!summary.IsSolutionUsable()) {
    return fail(Errc::numeric, "calibration refinement failed: " + summary.message);
  }

  Refined out;
  out.converged = summary.termination_type == ceres::CONVERGENCE;
  out.iterations = static_cast<int>(summary.iterations.size());
  out.solver_report = summary.BriefReport();
  out.intrinsics.fx = b.focal[0];
  out.intrinsics.fy = b.one_focal ? b.focal[0] * b.aspect : b.focal[1];
  out.intrinsics.cx = b.principal[0];
  out.intrinsics.cy = b.principal[1];
  const double* d = b.distortion;
  out.intrinsics.distortion = {d[0], d[1], d[2], d[3], d[4]};
  for (const PoseBlock& pose : b.poses) out.T_camera_view.push_back(from_block(pose));
  for (const Observation& o : observations) {
    out.residual_px.push_back(
        (predict_pixel(out.intrinsics, out.T_camera_view[o.view], o.point) - o.pixel).norm());
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  out.stddev = Intrinsics{nan, nan, nan, nan, {nan, nan, nan, nan, nan}};
  if (options.covariance && !options.fix_intrinsics)
    estimate_stddev(problem, b, summary.final_cost, observations.size(), options, out);
  return out;
}

}  // namespace arkiosk::calib::detail
