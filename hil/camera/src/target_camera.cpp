#include "arkiosk/hil_camera/target_camera.hpp"

#include <cmath>

#include <fmt/format.h>

#include "frame_pacing.hpp"

namespace arkiosk::hil {
namespace {

constexpr int kRays = 3;                   // per pixel and axis
constexpr std::uint8_t kBlack = 20, kWhite = 235, kWall = 110;

}  // namespace

Result<std::unique_ptr<TargetCamera>> TargetCamera::create(const TargetCameraOptions& options) {
  if (auto ok = check_intrinsics(options.intrinsics, options.size, "target camera"); !ok) {
    return tl::unexpected(ok.error());
  }
  if (!options.intrinsics.distortion.is_zero()) {
    return fail(Errc::invalid_argument, "target camera: it renders a pinhole; give it no lens distortion");
  }
  if (options.columns < 2 || options.rows < 2) {
    return fail(Errc::invalid_argument,
                fmt::format("target camera: a board of {}x{} inner corners; it needs at least 2x2",
                            options.columns, options.rows));
  }
  if (!(options.square_m > 0) || !std::isfinite(options.square_m)) {
    return fail(Errc::invalid_argument, "target camera: the square must be a positive length in metres");
  }
  if (!(options.rate_hz >= 0) || !std::isfinite(options.rate_hz)) {
    return fail(Errc::invalid_argument, "target camera: the rate must be 0 or more frames per second");
  }
  std::unique_ptr<TargetCamera> camera(new TargetCamera(options));
  camera->start_ns_ = monotonic_ns();
  camera->status_.state = "running";
  return camera;
}

void TargetCamera::set_pose(std::optional<Transform> T_camera_target) {
  const std::lock_guard lock(mutex_);
  pose_ = std::move(T_camera_target);
}

std::shared_ptr<std::vector<std::uint8_t>> TargetCamera::draw(const std::optional<Transform>& pose) const {
  const int w = options_.size.width, h = options_.size.height;
  auto rgb = std::make_shared<std::vector<std::uint8_t>>(static_cast<std::size_t>(3 * w * h), kWall);
  if (!pose) return rgb;
  const Intrinsics& k = options_.intrinsics;
  // Each ray from the camera's centre, in the target's frame: origin o, direction
  // R^T (x, y, 1). The direction is affine in the pixel, so it is built from columns
  // here and plain doubles in the loop (a sanitizer's debug build runs this too).
  const Eigen::Matrix3d Rt = pose->linear().transpose();
  const Vec3 o = -(Rt * pose->translation());
  const Vec3 du_v = Rt.col(0) / k.fx, dv_v = Rt.col(1) / k.fy;           // per pixel right, down
  const Vec3 d0_v = Rt.col(2) - k.cx * du_v - k.cy * dv_v;               // the ray through (0, 0)
  const double du[3] = {du_v.x(), du_v.y(), du_v.z()}, dv[3] = {dv_v.x(), dv_v.y(), dv_v.z()};
  const double d0[3] = {d0_v.x(), d0_v.y(), d0_v.z()}, ox = o.x(), oy = o.y(), oz = o.z();
  const double sq = options_.square_m;
  const double x_min = -2 * sq, x_max = (options_.columns + 1) * sq;  // squares and margin
  const double y_min = -2 * sq, y_max = (options_.rows + 1) * sq;
  const int columns = options_.columns, rows = options_.rows;
  const auto colour = [&](double pu, double pv) -> int {
    const double dx = d0[0] + pu * du[0] + pv * dv[0];
    const double dy = d0[1] + pu * du[1] + pv * dv[1];
    const double dz = d0[2] + pu * du[2] + pv * dv[2];
    const double s = dz != 0 ? -oz / dz : -1.0;
    if (!(s > 0)) return kWall;
    const double x = ox + s * dx, y = oy + s * dy;
    if (!(x >= x_min && x < x_max && y >= y_min && y < y_max)) return kWall;
    const int col = static_cast<int>(std::floor(x / sq)) + 1;  // squares 0..columns
    const int row = static_cast<int>(std::floor(y / sq)) + 1;
    const bool square = col >= 0 && col <= columns && row >= 0 && row <= rows;
    return square && (col + row) % 2 == 0 ? kBlack : kWhite;
  };
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      int sum = 0;
      // Pixel (u, v) covers [u - 0.5, u + 0.5): OpenCV's convention, centres on integers.
      for (int j = 0; j < kRays; ++j)
        for (int i = 0; i < kRays; ++i) sum += colour(u - 0.5 + (i + 0.5) / kRays, v - 0.5 + (j + 0.5) / kRays);
      const auto grey = static_cast<std::uint8_t>((sum + kRays * kRays / 2) / (kRays * kRays));
      std::uint8_t* px = rgb->data() + 3 * (static_cast<std::size_t>(v) * w + u);
      px[0] = px[1] = px[2] = grey;
    }
  }
  return rgb;
}

Result<camera::CapturedFrame> TargetCamera::next(TimeNs timeout_ns) {
  if (auto due = detail::wait_for_frame(start_ns_, sequence_, options_.rate_hz, timeout_ns, describe()); !due) {
    return tl::unexpected(due.error());
  }
  const TimeNs captured_ns = monotonic_ns();
  std::optional<Transform> pose;
  {
    const std::lock_guard lock(mutex_);
    pose = pose_;
  }
  auto rgb = draw(pose);
  camera::CapturedFrame out;
  out.image.format = PixelFormat::rgb24;
  out.image.size = options_.size;
  out.image.planes[0] = {rgb->data(), 3 * options_.size.width};
  out.t_ns = captured_ns;
  out.sequence = sequence_++;
  out.buffer = std::move(rgb);
  const std::lock_guard lock(mutex_);
  ++status_.frames;
  return out;
}

std::string TargetCamera::describe() const {
  return fmt::format("emulated target camera {}x{} over a {}x{} chessboard of {} mm squares",
                     options_.size.width, options_.size.height, options_.columns, options_.rows,
                     1e3 * options_.square_m);
}

camera::SourceStatus TargetCamera::status() const {
  const std::lock_guard lock(mutex_);
  return status_;
}

}  // namespace arkiosk::hil
