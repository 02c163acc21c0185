#include "arkiosk/calib/camera_calibration.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/SVD>
#include <fmt/format.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "point_sets.hpp"
#include "reprojection.hpp"

namespace arkiosk::calib {
namespace {

constexpr std::size_t kMinSingleViewPoints = 6;
constexpr std::size_t kMinPlanarViews = 3;
constexpr std::size_t kMinPointsPerView = 6;
constexpr int kCoverageColumns = 8, kCoverageRows = 6;

Status check_options(const CameraCalibrationOptions& o) {
  if (o.distortion_terms != 0 && o.distortion_terms != 2 && o.distortion_terms != 3 &&
      o.distortion_terms != 5) {
    return fail(Errc::invalid_argument,
                fmt::format("distortion terms must be 0, 2, 3 or 5, not {}", o.distortion_terms));
  }
  if (!(o.max_rms_px > 0)) return fail(Errc::invalid_argument, "the RMS gate must be positive");
  return {};
}

Status check_view_points(std::span<const PointPixel> points, std::string_view what) {
  std::vector<Vec3> p;
  std::vector<Vec2> px;
  for (const PointPixel& pp : points) {
    p.push_back(pp.point);
    px.push_back(pp.pixel);
  }
  if (auto ok = detail::check_finite(p, what); !ok) return ok;
  if (auto ok = detail::check_finite(px, what); !ok) return ok;
  if (auto dup = detail::find_duplicate(p, 1e-9)) {
    return fail(Errc::invalid_argument,
                fmt::format("{} points {} and {} are the same point ({:.6g}, {:.6g}, {:.6g})", what,
                            dup->first + 1, dup->second + 1, p[dup->first].x(), p[dup->first].y(),
                            p[dup->first].z()));
  }
  return {};
}

// Normalised DLT (Hartley): the 3x4 projection matrix from >= 6 non-coplanar points.
Eigen::Matrix<double, 3, 4> dlt(std::span<const PointPixel> points) {
  Vec3 c3 = Vec3::Zero();
  Vec2 c2 = Vec2::Zero();
  for (const auto& p : points) {
    c3 += p.point;
    c2 += p.pixel;
  }
  const double n = static_cast<double>(points.size());
  c3 /= n;
  c2 /= n;
  double s3 = 0, s2 = 0;
  for (const auto& p : points) {
    s3 += (p.point - c3).norm();
    s2 += (p.pixel - c2).norm();
  }
  s3 = std::sqrt(3.0) * n / s3;
  s2 = std::sqrt(2.0) * n / s2;
  Eigen::MatrixXd a(2 * points.size(), 12);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Vec3 X = (points[i].point - c3) * s3;
    const Vec2 x = (points[i].pixel - c2) * s2;
    const Eigen::RowVector4d h(X.x(), X.y(), X.z(), 1.0);
    a.row(2 * i) << h, Eigen::RowVector4d::Zero(), -x.x() * h;
    a.row(2 * i + 1) << Eigen::RowVector4d::Zero(), h, -x.y() * h;
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeFullV);
  const Eigen::VectorXd v = svd.matrixV().col(11);
  Eigen::Matrix<double, 3, 4> pn;
  pn << v.segment<4>(0).transpose(), v.segment<4>(4).transpose(), v.segment<4>(8).transpose();
  Mat3 t2 = Mat3::Identity();
  t2.topLeftCorner<2, 2>() *= s2;
  t2.block<2, 1>(0, 2) = -s2 * c2;
  Mat4 t3 = Mat4::Identity();
  t3.topLeftCorner<3, 3>() *= s3;
  t3.block<3, 1>(0, 3) = -s3 * c3;
  return t2.inverse() * pn * t3;
}

struct Decomposed {
  Intrinsics k;
  Transform T_camera_world;
};

// P = K [R | t] with K's diagonal positive and det R = +1 (OpenCV's RQ decomposition).
Decomposed decompose(Eigen::Matrix<double, 3, 4> p) {
  if (p.leftCols<3>().determinant() < 0) p = -p;
  cv::Mat pm, km, rm, cm;
  cv::eigen2cv(p, pm);
  cv::decomposeProjectionMatrix(pm, km, rm, cm);
  Mat3 k, r;
  Eigen::Vector4d c;
  cv::cv2eigen(km, k);
  cv::cv2eigen(rm, r);
  cv::cv2eigen(cm, c);
  const Eigen::DiagonalMatrix<double, 3> d(k(0, 0) < 0 ? -1 : 1, k(1, 1) < 0 ? -1 : 1,
                                           k(2, 2) < 0 ? -1 : 1);
  k = k * d;
  r = d * r;
  k /= k(2, 2);
  const Vec3 centre = c.head<3>() / c(3);
  Decomposed out;
  out.k.fx = k(0, 0);
  out.k.fy = k(1, 1);
  out.k.cx = k(0, 2);
  out.k.cy = k(1, 2);
  out.T_camera_world = make_transform(nearest_rotation(r), -nearest_rotation(r) * centre);
  return out;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

// Fills in every figure of quality from the refined solution.
CameraCalibration assess(const detail::Refined& refined, std::span<const CalibrationView> views,
                         ImageSize size, const CameraCalibrationOptions& options, bool planar) {
  CameraCalibration c;
  c.intrinsics = refined.intrinsics;
  c.stddev = refined.stddev;
  c.size = size;
  c.solver_report = refined.solver_report;
  std::vector<bool> cells(kCoverageColumns * kCoverageRows, false);
  double total_sq = 0;
  std::size_t total_n = 0, index = 0;
  for (std::size_t v = 0; v < views.size(); ++v) {
    ViewQuality q;
    q.name = views[v].name;
    q.points = views[v].points.size();
    q.T_camera_view = refined.T_camera_view[v];
    double sq = 0;
    for (std::size_t i = 0; i < views[v].points.size(); ++i, ++index) {
      const double r = refined.residual_px[index];
      sq += r * r;
      if (r > q.max_px) q.max_px = r;
      if (r > c.max_px) {
        c.max_px = r;
        c.max_view = v;
        c.max_point = i;
      }
      const Vec2& px = views[v].points[i].pixel;
      const int cx = std::clamp(static_cast<int>(px.x() * kCoverageColumns / size.width), 0, kCoverageColumns - 1);
      const int cy = std::clamp(static_cast<int>(px.y() * kCoverageRows / size.height), 0, kCoverageRows - 1);
      cells[static_cast<std::size_t>(cy * kCoverageColumns + cx)] = true;
    }
    q.rms_px = std::sqrt(sq / static_cast<double>(q.points));
    total_sq += sq;
    total_n += q.points;
    c.views.push_back(q);
  }
  c.rms_px = std::sqrt(total_sq / static_cast<double>(total_n));
  c.coverage = static_cast<double>(std::count(cells.begin(), cells.end(), true)) /
               static_cast<double>(cells.size());

  if (planar) {
    std::vector<double> rms;
    for (const auto& q : c.views) rms.push_back(q.rms_px);
    const double typical = median(rms);
    for (auto& q : c.views) {
      if (q.rms_px > options.outlier_factor * typical) {
        q.outlier = true;
        c.warnings.push_back(fmt::format(
            "outlier view: {} has an RMS of {:.3f} px, over {:.0f}x the median view's {:.3f} px; "
            "retake it or leave it out",
            q.name, q.rms_px, options.outlier_factor, typical));
      }
    }
    if (c.views.size() < options.recommended_views) {
      c.warnings.push_back(fmt::format("too few views: {} used, {} or more recommended",
                                       c.views.size(), options.recommended_views));
    }
  }
  if (c.coverage < options.min_coverage) {
    c.warnings.push_back(fmt::format(
        "poor coverage of the image: points fall in {:.0f} % of it; move the target into the "
        "corners and edges too",
        100.0 * c.coverage));
  }
  if (!refined.converged) c.warnings.push_back("the refinement stopped before it converged");
  if (!refined.stddev_known) {
    c.warnings.push_back("the parameters' standard deviations could not be computed (too few points "
                         "for the parameters estimated)");
  }
  if (!std::isfinite(c.rms_px)) {
    c.verdict = CalibrationVerdict::error_too_high;
    c.message = "error too high: the solution puts points behind the camera; check that each "
                "pixel belongs to its point";
  } else if (!(c.rms_px <= options.max_rms_px)) {
    c.verdict = CalibrationVerdict::error_too_high;
    c.message = fmt::format("error too high: RMS {:.3f} px exceeds {:.3f} px; check the picked "
                            "points and the target's dimensions",
                            c.rms_px, options.max_rms_px);
  } else {
    c.message = fmt::format("ok: RMS {:.3f} px over {} points in {} view(s), largest {:.3f} px{}",
                            c.rms_px, total_n, c.views.size(), c.max_px,
                            c.rms_px < 0.5 ? " (very good)" : "");
  }
  return c;
}

std::vector<detail::Observation> observations_of(std::span<const CalibrationView> views) {
  std::vector<detail::Observation> obs;
  for (std::size_t v = 0; v < views.size(); ++v)
    for (const PointPixel& p : views[v].points) obs.push_back({v, p.point, p.pixel});
  return obs;
}

}  // namespace

std::string_view to_string(CalibrationVerdict v) {
  switch (v) {
    case CalibrationVerdict::ok: return "ok";
    case CalibrationVerdict::error_too_high: return "error too high";
  }
  return "?";
}

Result<CameraCalibration> calibrate_single_view(std::span<const PointPixel> points, ImageSize size,
                                                const CameraCalibrationOptions& options) {
  if (auto ok = check_options(options); !ok) return tl::unexpected(ok.error());
  if (size.width <= 0 || size.height <= 0) {
    return fail(Errc::invalid_argument, fmt::format("image size {}x{} must be positive", size.width, size.height));
  }
  if (points.size() < kMinSingleViewPoints) {
    return fail(Errc::invalid_argument,
                fmt::format("too few points: {} given, the single-view calibration (DLT) needs at "
                            "least {} non-coplanar points",
                            points.size(), kMinSingleViewPoints));
  }
  // At least twice as many residuals as unknowns, or the fit is exact and proves nothing.
  const std::size_t unknowns = (options.fix_aspect ? 1u : 2u) + 2u +
                               static_cast<std::size_t>(options.distortion_terms) + 6u;
  if (points.size() < unknowns) {
    return fail(Errc::invalid_argument,
                fmt::format("too few points: {} given; with {} distortion terms the single-view "
                            "calibration has {} unknowns and needs at least {} points",
                            points.size(), options.distortion_terms, unknowns, unknowns));
  }
  if (auto ok = check_view_points(points, "calibration"); !ok) return tl::unexpected(ok.error());
  std::vector<Vec3> p;
  for (const auto& pp : points) p.push_back(pp.point);
  const Vec3 extent = detail::principal_extents(p);
  if (extent(1) < 1e-3 * extent(0)) {
    return fail(Errc::invalid_argument,
                "the calibration points are collinear: they must span three dimensions");
  }
  if (extent(2) < 0.01 * extent(0)) {
    return fail(Errc::invalid_argument,
                fmt::format("the calibration points are coplanar (their thickness is {:.2g} % of "
                            "their extent): the single-view DLT needs points off one plane; use "
                            "the planar target path (--images) for a flat target",
                            100.0 * extent(2) / extent(0)));
  }
  const Decomposed initial = decompose(dlt(points));
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!((initial.T_camera_world * points[i].point).z() > 0)) {
      return fail(Errc::numeric, fmt::format("the DLT puts calibration point {} behind the camera; "
                                             "check that each pixel belongs to its point",
                                             i + 1));
    }
  }
  const CalibrationView view{"view 1", {points.begin(), points.end()}};
  const auto obs = observations_of(std::span(&view, 1));
  detail::RefineOptions refine;
  refine.fix_aspect = options.fix_aspect;
  refine.distortion_terms = options.distortion_terms;
  Intrinsics start = initial.k;
  if (options.fix_aspect) start.fy = start.fx = 0.5 * (start.fx + start.fy);
  auto refined = detail::refine_reprojection(start, {initial.T_camera_world}, obs, refine);
  if (!refined) return tl::unexpected(refined.error());
  return assess(*refined, std::span(&view, 1), size, options, false);
}

Result<CameraCalibration> calibrate_planar(std::span<const CalibrationView> views, ImageSize size,
                                           const CameraCalibrationOptions& options) {
  if (auto ok = check_options(options); !ok) return tl::unexpected(ok.error());
  if (size.width <= 0 || size.height <= 0) {
    return fail(Errc::invalid_argument, fmt::format("image size {}x{} must be positive", size.width, size.height));
  }
  if (views.size() < kMinPlanarViews) {
    return fail(Errc::invalid_argument,
                fmt::format("too few views: {} with the target found, the planar calibration needs "
                            "at least {} (10 or more recommended)",
                            views.size(), kMinPlanarViews));
  }
  std::vector<std::vector<cv::Point3f>> object(views.size());
  std::vector<std::vector<cv::Point2f>> image(views.size());
  for (std::size_t v = 0; v < views.size(); ++v) {
    const auto& view = views[v];
    if (view.points.size() < kMinPointsPerView) {
      return fail(Errc::invalid_argument,
                  fmt::format("view {} has {} points; each view needs at least {}", view.name,
                              view.points.size(), kMinPointsPerView));
    }
    if (auto ok = check_view_points(view.points, view.name); !ok) return tl::unexpected(ok.error());
    for (const auto& p : view.points) {
      if (std::abs(p.point.z()) > 1e-9) {
        return fail(Errc::invalid_argument,
                    fmt::format("view {}: a planar target's points must have z = 0", view.name));
      }
      object[v].emplace_back(static_cast<float>(p.point.x()), static_cast<float>(p.point.y()), 0.0f);
      image[v].emplace_back(static_cast<float>(p.pixel.x()), static_cast<float>(p.pixel.y()));
    }
  }
  // OpenCV's initial estimate: intrinsics from the views' homographies, then each pose.
  cv::Mat k0;
  try {
    k0 = cv::initCameraMatrix2D(object, image, cv::Size(size.width, size.height),
                                options.fix_aspect ? 1.0 : 0.0);
  } catch (const cv::Exception& e) {
    return fail(Errc::numeric, std::string("no initial estimate from the views: ") + e.what());
  }
  Intrinsics start;
  start.fx = k0.at<double>(0, 0);
  start.fy = k0.at<double>(1, 1);
  start.cx = k0.at<double>(0, 2);
  start.cy = k0.at<double>(1, 2);
  if (options.fix_aspect) start.fy = start.fx;
  std::vector<Transform> poses;
  for (std::size_t v = 0; v < views.size(); ++v) {
    cv::Mat rvec, tvec;
    bool solved = false;
    try {
      solved = cv::solvePnP(object[v], image[v], k0, cv::noArray(), rvec, tvec);
    } catch (const cv::Exception& e) {
      return fail(Errc::numeric, "no initial pose for view " + views[v].name + ": " + e.what());
    }
    if (!solved) return fail(Errc::numeric, "no initial pose for view " + views[v].name);
    const Vec3 r(rvec.at<double>(0), rvec.at<double>(1), rvec.at<double>(2));
    const Vec3 t(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
    poses.push_back(make_transform(rotation_from_rotvec(r), t));
  }
  detail::RefineOptions refine;
  refine.fix_aspect = options.fix_aspect;
  refine.distortion_terms = options.distortion_terms;
  auto refined = detail::refine_reprojection(start, poses, observations_of(views), refine);
  if (!refined) return tl::unexpected(refined.error());
  return assess(*refined, views, size, options, true);
}

Result<std::pair<int, int>> parse_board_size(std::string_view text) {
  const auto x = text.find_first_of("xX");
  int a = 0, b = 0;
  const auto number = [](std::string_view s, int& out) {
    if (s.empty() || s.size() > 5) return false;
    out = 0;
    for (char ch : s) {
      if (ch < '0' || ch > '9') return false;
      out = out * 10 + (ch - '0');
    }
    return out >= 2;
  };
  if (x == std::string_view::npos || !number(text.substr(0, x), a) || !number(text.substr(x + 1), b)) {
    return fail(Errc::invalid_argument,
                fmt::format("board size '{}' must be COLUMNSxROWS, each 2 or more, like 9x6", text));
  }
  return std::pair{a, b};
}

}  // namespace arkiosk::calib
