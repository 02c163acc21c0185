#include "arkiosk/world/stereo_rig.hpp"

#include <cmath>
#include <cstdio>
#include <cstdint>
#include <numbers>
#include <string>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace arkiosk::world {

struct StereoRectifier::State {
  StereoRig rig;
  double f = 0, baseline = 0;
  Mat3 R1 = Mat3::Identity();
  cv::Mat map_left[2], map_right[2];  // fixed-point remap tables (CV_16SC2 + CV_16UC1)
  cv::Mat valid_left, valid_right;    // rectified pixels a matching window may use
  // Per original left pixel: the rectified pixel its ray falls on (index -1: none), and
  // Z_left / Z_rectified along that ray. The column is kept to spare a division per pixel.
  struct Tap {
    std::int32_t index = -1;
    std::int32_t column = 0;
    float z_scale = 0;
  };
  std::vector<Tap> taps;
};

namespace {

const auto bad_rig = [](const std::string& what) { return fail(Errc::invalid_argument, "stereo rig: " + what); };

cv::Mat camera_matrix(const Intrinsics& k) {
  return (cv::Mat_<double>(3, 3) << k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
}

cv::Mat distortion(const Intrinsics& k) {
  const Distortion& d = k.distortion;
  return (cv::Mat_<double>(1, 5) << d.k1, d.k2, d.p1, d.p2, d.k3);
}

std::string num(double x) {
  char text[32];
  std::snprintf(text, sizeof text, "%.4g", x);
  return text;
}

std::string size_text(ImageSize s) { return std::to_string(s.width) + "x" + std::to_string(s.height); }

Status check_image(const GreyImage& g, ImageSize rig, const char* which) {
  if (g.size.width != rig.width || g.size.height != rig.height) {
    return fail(Errc::invalid_argument, std::string("stereo: the ") + which + " image is " + size_text(g.size) +
                                            " but the rig's cameras are " + size_text(rig));
  }
  if (g.px.size() != static_cast<std::size_t>(rig.width) * static_cast<std::size_t>(rig.height)) {
    return fail(Errc::invalid_argument, std::string("stereo: the ") + which + " image holds " +
                                            std::to_string(g.px.size()) + " pixels, not its " + size_text(g.size));
  }
  return {};
}

// Remap tables for one camera, and the rectified pixels whose source lies inside its
// image, shrunk by the largest matching window's half-width (11 / 2) so that no window
// reads the empty border.
void rectify_maps(const Intrinsics& k, ImageSize size, const cv::Mat& R, const cv::Mat& P, cv::Mat (&maps)[2],
                  cv::Mat& valid) {
  const cv::Size sz(size.width, size.height);
  cv::Mat mx, my;
  cv::initUndistortRectifyMap(camera_matrix(k), distortion(k), R, P, sz, CV_32FC1, mx, my);
  valid = cv::Mat(sz, CV_8UC1);
  for (int v = 0; v < sz.height; ++v)
    for (int u = 0; u < sz.width; ++u) {
      const float x = mx.at<float>(v, u), y = my.at<float>(v, u);
      const bool inside = x >= 0 && y >= 0 && x <= static_cast<float>(sz.width - 1) && y <= static_cast<float>(sz.height - 1);
      valid.at<std::uint8_t>(v, u) = inside ? 255 : 0;
    }
  cv::erode(valid, valid, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(11, 11)), cv::Point(-1, -1), 1,
            cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::convertMaps(mx, my, maps[0], maps[1], CV_16SC2);
}

cv::Mat view(const GreyImage& g) {
  return cv::Mat(g.size.height, g.size.width, CV_8UC1, const_cast<std::uint8_t*>(g.px.data()));
}

}  // namespace

Result<StereoRectifier> StereoRectifier::create(const StereoRig& rig, const RectifyOptions& options) {
  if (auto ok = check_intrinsics(rig.left, rig.size, "stereo rig: left camera"); !ok) return tl::unexpected(ok.error());
  if (auto ok = check_intrinsics(rig.right, rig.size, "stereo rig: right camera"); !ok) return tl::unexpected(ok.error());
  if (!(options.alpha >= 0.0 && options.alpha <= 1.0)) {
    return bad_rig("alpha " + num(options.alpha) + " must be from 0 (crop) to 1 (keep every pixel)");
  }
  const Transform& T = rig.T_right_left;
  if (!T.matrix().allFinite() || !is_rotation(T.linear(), 1e-6)) {
    return bad_rig("T_right_left must be finite and rigid (an orthonormal rotation)");
  }
  // The right camera's centre in the left camera's frame.
  const Vec3 c = -(T.linear().transpose() * T.translation());
  if (c.norm() < 1e-3) {
    return bad_rig("the cameras are " + num(1e3 * c.norm()) + " mm apart: a baseline of at least 1 mm is needed");
  }
  const double cos30 = std::cos(30.0 * std::numbers::pi / 180.0);
  if (c.x() < cos30 * c.norm()) {
    return bad_rig("the right camera's centre lies at (" + num(c.x()) + ", " + num(c.y()) + ", " + num(c.z()) +
                   ") m in the left camera's frame: it must lie along the left camera's +x (within 30 degrees)");
  }
  const double turn = Eigen::AngleAxisd(T.linear()).angle();
  if (turn > 30.0 * std::numbers::pi / 180.0) {
    return bad_rig("the cameras are turned " + num(turn * 180.0 / std::numbers::pi) +
                   " degrees apart; at most 30 can be rectified");
  }

  auto s = std::make_unique<State>();
  s->rig = rig;
  const cv::Size sz(rig.size.width, rig.size.height);
  cv::Mat R(3, 3, CV_64F), t(3, 1, CV_64F), R1, R2, P1, P2, Q;
  for (int i = 0; i < 3; ++i) {
    t.at<double>(i) = T.translation()[i];
    for (int j = 0; j < 3; ++j) R.at<double>(i, j) = T.linear()(i, j);
  }
  try {
    cv::stereoRectify(camera_matrix(rig.left), distortion(rig.left), camera_matrix(rig.right), distortion(rig.right),
                      sz, R, t, R1, R2, P1, P2, Q, cv::CALIB_ZERO_DISPARITY, options.alpha);
    s->f = P1.at<double>(0, 0);
    s->baseline = -P2.at<double>(0, 3) / P2.at<double>(0, 0);
    if (!(s->f > 0 && std::isfinite(s->f) && s->baseline > 0 && std::isfinite(s->baseline)) ||
        P2.at<double>(1, 3) != 0.0) {
      return fail(Errc::numeric, "stereo rig: rectification gave no horizontal pair (focal " + num(s->f) +
                                     " px, baseline " + num(s->baseline) + " m); check T_right_left");
    }
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) s->R1(i, j) = R1.at<double>(i, j);
    rectify_maps(rig.left, rig.size, R1, P1, s->map_left, s->valid_left);
    rectify_maps(rig.right, rig.size, R2, P2, s->map_right, s->valid_right);
  } catch (const cv::Exception& e) {
    return fail(Errc::numeric, std::string("stereo rig: OpenCV could not rectify it: ") + e.what());
  }

  // Where each original left pixel's ray lands in the rectified left image.
  auto model = CameraModel::create(rig.left, rig.size);
  if (!model) return tl::unexpected(model.error());
  const double cx = P1.at<double>(0, 2), cy = P1.at<double>(1, 2);
  const std::size_t n = static_cast<std::size_t>(rig.size.width) * static_cast<std::size_t>(rig.size.height);
  s->taps.assign(n, {});
  for (int v = 0; v < rig.size.height; ++v)
    for (int u = 0; u < rig.size.width; ++u) {
      const auto ray = model->pixel_to_ray(Vec2(u, v));  // (x/z, y/z, 1) in the left camera
      if (!ray) continue;
      const Vec3 p = s->R1 * *ray;
      if (!(p.z() > 1e-6)) continue;
      const long ur = std::lround(s->f * p.x() / p.z() + cx), vr = std::lround(s->f * p.y() / p.z() + cy);
      if (ur < 0 || vr < 0 || ur >= rig.size.width || vr >= rig.size.height) continue;
      const auto i = static_cast<std::size_t>(v) * static_cast<std::size_t>(rig.size.width) + static_cast<std::size_t>(u);
      // Z_left = Z_rectified / (R1 ray).z
      s->taps[i] = {static_cast<std::int32_t>(vr * rig.size.width + ur), static_cast<std::int32_t>(ur),
                    static_cast<float>(1.0 / p.z())};
    }
  return StereoRectifier(std::move(s));
}

StereoRectifier::StereoRectifier(std::unique_ptr<State> state) : state_(std::move(state)) {}
StereoRectifier::~StereoRectifier() = default;
StereoRectifier::StereoRectifier(StereoRectifier&&) noexcept = default;
StereoRectifier& StereoRectifier::operator=(StereoRectifier&&) noexcept = default;

const StereoRig& StereoRectifier::rig() const { return state_->rig; }
double StereoRectifier::focal_px() const { return state_->f; }
double StereoRectifier::baseline_m() const { return state_->baseline; }
const Mat3& StereoRectifier::R1() const { return state_->R1; }

Result<std::pair<GreyImage, GreyImage>> StereoRectifier::rectify(const GreyImage& left, const GreyImage& right) const {
  const State& s = *state_;
  if (auto ok = check_image(left, s.rig.size, "left"); !ok) return tl::unexpected(ok.error());
  if (auto ok = check_image(right, s.rig.size, "right"); !ok) return tl::unexpected(ok.error());
  std::pair<GreyImage, GreyImage> out{{s.rig.size, std::vector<std::uint8_t>(left.px.size())},
                                      {s.rig.size, std::vector<std::uint8_t>(right.px.size())}};
  cv::Mat l = view(out.first), r = view(out.second);  // remap writes into our buffers
  cv::remap(view(left), l, s.map_left[0], s.map_left[1], cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::remap(view(right), r, s.map_right[0], s.map_right[1], cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
  return out;
}

Result<DepthMap> StereoRectifier::depth_from_disparity(const Disparity& d) const {
  const State& s = *state_;
  const int w = s.rig.size.width;
  if (d.size.width != w || d.size.height != s.rig.size.height || d.px.size() != s.taps.size()) {
    return fail(Errc::invalid_argument, "stereo: the disparity map is " + size_text(d.size) +
                                            " but the rig's cameras are " + size_text(s.rig.size));
  }
  DepthMap out{s.rig.size, std::vector<float>(s.taps.size(), 0.0f)};
  const auto fb = static_cast<float>(s.f * s.baseline);
  const std::uint8_t* valid_l = s.valid_left.ptr<std::uint8_t>();
  const std::uint8_t* valid_r = s.valid_right.ptr<std::uint8_t>();
  for (std::size_t i = 0; i < s.taps.size(); ++i) {
    const State::Tap& t = s.taps[i];
    if (t.index < 0 || !valid_l[t.index]) continue;
    const float disparity = d.px[static_cast<std::size_t>(t.index)];
    if (!(disparity > 0.0f)) continue;  // NaN: no match
    // The match's column; disparity <= column here, as the matcher searches no further.
    const auto u_right = static_cast<std::int32_t>(static_cast<float>(t.column) - disparity + 0.5f);
    if (u_right < 0 || !valid_r[t.index - t.column + u_right]) continue;  // it matched the empty border
    out.z_m[i] = t.z_scale * fb / disparity;
  }
  return out;
}

Result<DepthMap> StereoRectifier::depth(const GreyImage& left, const GreyImage& right, const StereoOptions& o) const {
  auto pair = rectify(left, right);
  if (!pair) return tl::unexpected(pair.error());
  auto d = stereo_disparity(pair->first, pair->second, o);
  if (!d) return tl::unexpected(d.error());
  return depth_from_disparity(*d);
}

}  // namespace arkiosk::world
