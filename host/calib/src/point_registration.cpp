#include "arkiosk/calib/point_registration.hpp"

#include <cmath>

#include <ceres/ceres.h>
#include <Eigen/Geometry>
#include <fmt/format.h>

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

}  // namespace

std::string_view to_string(RegistrationVerdict v) {
  return v == RegistrationVerdict::ok ? "ok" : "error too high";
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

  const auto n = static_cast<Eigen::Index>(model.size());
  Eigen::Matrix3Xd src(3, n), dst(3, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    src.col(i) = model[static_cast<std::size_t>(i)];
    dst.col(i) = world[static_cast<std::size_t>(i)];
  }
  PointRegistration out;
  out.T_world_model.matrix() = Eigen::umeyama(src, dst, /*with_scaling=*/false);
  if (options.refine) out.T_world_model = refine(out.T_world_model, model, world, options.robust_loss_m);

  double sq = 0;
  for (std::size_t i = 0; i < model.size(); ++i) {
    const double r = (out.T_world_model * model[i] - world[i]).norm();
    out.residual_m.push_back(r);
    sq += r * r;
  }
  const double count = static_cast<double>(model.size());
  out.fre_m = std::sqrt(sq / count);
  out.fle_m = count > 2 ? out.fre_m * std::sqrt(count / (count - 2)) : out.fre_m;
  for (const Vec3& t : targets_model)
    out.targets.push_back({t, out.T_world_model * t, expected_tre(model, t, out.fle_m)});
  if (out.fre_m > options.max_fre_m) {
    out.verdict = RegistrationVerdict::error_too_high;
    std::size_t worst = 0;
    for (std::size_t i = 1; i < out.residual_m.size(); ++i)
      if (out.residual_m[i] > out.residual_m[worst]) worst = i;
    out.message = fmt::format("error too high: FRE {:.3f} mm exceeds {:.3f} mm; landmark {} is off "
                              "by {:.3f} mm (a wrong pairing or a bad touch?)",
                              1e3 * out.fre_m, 1e3 * options.max_fre_m, worst + 1,
                              1e3 * out.residual_m[worst]);
  } else {
    out.message = fmt::format("ok: FRE {:.3f} mm over {} landmarks (implied FLE {:.3f} mm)",
                              1e3 * out.fre_m, model.size(), 1e3 * out.fle_m);
  }
  return out;
}

}  // namespace arkiosk::calib
