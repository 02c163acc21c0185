#include "arkiosk/calib/image_registration.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <opencv2/calib3d.hpp>

#include "point_sets.hpp"
#include "reprojection.hpp"

namespace arkiosk::calib {
namespace {

constexpr std::size_t kMinLandmarks = 4;

PoseCandidate score(const Transform& T, std::span<const PointPixel> landmarks, const Intrinsics& k) {
  PoseCandidate c;
  c.T_camera_model = T;
  double sq = 0;
  for (const PointPixel& l : landmarks) {
    const double r = (detail::predict_pixel(k, T, l.point) - l.pixel).norm();
    sq += r * r;
    c.max_px = std::max(c.max_px, std::isfinite(r) ? r : HUGE_VAL);
  }
  c.rms_px = std::sqrt(sq / static_cast<double>(landmarks.size()));
  if (!std::isfinite(c.rms_px)) c.rms_px = HUGE_VAL;  // a landmark behind the camera
  return c;
}

}  // namespace

Result<ImageRegistration> register_image(std::span<const PointPixel> landmarks,
                                         const CameraModel& camera,
                                         const ImageRegistrationOptions& options) {
  if (landmarks.size() < kMinLandmarks) {
    return fail(Errc::invalid_argument,
                fmt::format("too few landmarks: {} given, image registration needs at least {}",
                            landmarks.size(), kMinLandmarks));
  }
  std::vector<Vec3> points;
  std::vector<Vec2> pixels;
  for (const auto& l : landmarks) {
    points.push_back(l.point);
    pixels.push_back(l.pixel);
  }
  if (auto ok = detail::check_finite(points, "model"); !ok) return tl::unexpected(ok.error());
  if (auto ok = detail::check_finite(pixels, "image"); !ok) return tl::unexpected(ok.error());
  if (auto dup = detail::find_duplicate(points, 1e-9)) {
    return fail(Errc::invalid_argument, fmt::format("model landmarks {} and {} are the same point",
                                                    dup->first + 1, dup->second + 1));
  }
  const Vec3 extent = detail::principal_extents(points);
  if (extent(1) < 0.01 * extent(0)) {
    return fail(Errc::invalid_argument,
                "the model landmarks are collinear: the pose about their line is not determined");
  }
  const Intrinsics& k = camera.intrinsics();
  const cv::Matx33d kcv(k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
  const std::vector<double> dist = {k.distortion.k1, k.distortion.k2, k.distortion.p1,
                                    k.distortion.p2, k.distortion.k3};
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  for (const auto& l : landmarks) {
    object.emplace_back(l.point.x(), l.point.y(), l.point.z());
    image.emplace_back(l.pixel.x(), l.pixel.y());
  }
  ImageRegistration out;
  out.planar = extent(2) < options.planar_ratio * extent(0);
  std::vector<cv::Mat> rvecs, tvecs;
  try {
    cv::solvePnPGeneric(object, image, kcv, dist, rvecs, tvecs, false,
                        out.planar ? cv::SOLVEPNP_IPPE : cv::SOLVEPNP_SQPNP);
  } catch (const cv::Exception& e) {
    return fail(Errc::numeric, std::string("PnP failed: ") + e.what());
  }
  if (rvecs.empty()) return fail(Errc::numeric, "PnP found no pose for the landmarks");

  std::vector<detail::Observation> obs;
  for (const auto& l : landmarks) obs.push_back({0, l.point, l.pixel});
  detail::RefineOptions refine;
  refine.fix_intrinsics = true;
  refine.covariance = false;
  for (std::size_t i = 0; i < rvecs.size(); ++i) {
    const Vec3 r(rvecs[i].at<double>(0), rvecs[i].at<double>(1), rvecs[i].at<double>(2));
    const Vec3 t(tvecs[i].at<double>(0), tvecs[i].at<double>(1), tvecs[i].at<double>(2));
    Transform T = make_transform(rotation_from_rotvec(r), t);
    if (options.refine) {
      if (auto refined = detail::refine_reprojection(k, {T}, obs, refine)) T = refined->T_camera_view[0];
    }
    out.candidates.push_back(score(T, landmarks, k));
  }
  std::sort(out.candidates.begin(), out.candidates.end(),
            [](const PoseCandidate& a, const PoseCandidate& b) { return a.rms_px < b.rms_px; });
  const PoseCandidate& best = out.candidates.front();
  if (out.planar && out.candidates.size() > 1) {
    out.ambiguous = out.candidates[1].rms_px < options.ambiguity_ratio * std::max(best.rms_px, 0.05);
  }
  if (best.rms_px > options.max_rms_px) {
    out.verdict = RegistrationVerdict::error_too_high;
    out.message = fmt::format("error too high: the best pose leaves an RMS of {:.2f} px (over "
                              "{:.2f} px); check that each click belongs to its landmark",
                              best.rms_px, options.max_rms_px);
  } else {
    out.message = fmt::format("ok: RMS {:.3f} px over {} landmarks{}", best.rms_px, landmarks.size(),
                              out.ambiguous ? "; the planar set's flipped pose fits almost as well: "
                                              "add a landmark off the plane or check the result"
                                            : "");
  }
  return out;
}

}  // namespace arkiosk::calib
