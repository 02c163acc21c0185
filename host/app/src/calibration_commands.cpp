#include "arkiosk/app/calibration_commands.hpp"

#include "calib_output.hpp"

#include <glob.h>

#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>
#include <mutex>
#include <numbers>
#include <optional>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "arkiosk/calib/camera_calibration.hpp"
#include "arkiosk/calib/image_registration.hpp"
#include "arkiosk/calib/input_files.hpp"
#include "arkiosk/calib/pivot.hpp"
#include "arkiosk/calib/point_registration.hpp"
#include "arkiosk/calib/stored.hpp"
#include "arkiosk/calib/tracker_chain.hpp"
#include "arkiosk/core/log.hpp"
#include "arkiosk/tracker/stream.hpp"

namespace arkiosk::app {
namespace {

using calib_verbs::add_output_options;
using calib_verbs::failed;
using calib_verbs::finish;
using calib_verbs::kFailed;
using calib_verbs::kOk;
using calib_verbs::log;
using calib_verbs::open_store;
using calib_verbs::Output;
using calib_verbs::print;

struct CameraRequest {
  Output out;
  std::string images, points, board = "9x6", target = "chessboard", dictionary = "DICT_4X4_50";
  std::string units = "m", size, receiver_pose;
  double square_m = 0.025, marker_m = 0;
  bool fix_aspect = false;
  int distortion = -1;  // -1: the path's default (5 planar, 0 single view)
};

struct PointerRequest {
  Output out;
  std::string poses, units = "mm";
  bool robust = false;
  double live_s = 0;   // > 0: record the pointer from the tracker for this long instead
  std::string serial;  // which tracker, for --live
};

Result<std::vector<std::string>> expand_glob(const std::string& pattern) {
  glob_t g{};
  const int rc = ::glob(pattern.c_str(), 0, nullptr, &g);
  std::vector<std::string> files;
  if (rc == 0) files.assign(g.gl_pathv, g.gl_pathv + g.gl_pathc);
  ::globfree(&g);
  if (files.empty()) return fail(Errc::not_found, "no images match '" + pattern + "'");
  return files;  // glob(3) sorts them
}

Result<ImageSize> parse_size(const std::string& text, const Settings& settings) {
  if (text.empty()) return ImageSize{settings.camera_width, settings.camera_height};
  auto wh = calib::parse_board_size(text);
  if (!wh) return fail(Errc::invalid_argument, "image size '" + text + "' must be WIDTHxHEIGHT, like 640x480");
  return ImageSize{wh->first, wh->second};
}

nlohmann::json camera_json(const calib::CameraCalibration& c, std::string_view method) {
  nlohmann::json views = nlohmann::json::array();
  for (const auto& v : c.views)
    views.push_back({{"name", v.name}, {"points", v.points}, {"rms_px", v.rms_px},
                     {"max_px", v.max_px}, {"outlier", v.outlier}});
  const auto sd = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  const auto& s = c.stddev;
  return {{"method", method},
          {"intrinsics", calib::intrinsics_json(c.intrinsics, c.size)},
          {"stddev", {{"fx", sd(s.fx)}, {"fy", sd(s.fy)}, {"cx", sd(s.cx)}, {"cy", sd(s.cy)},
                      {"distortion", {sd(s.distortion.k1), sd(s.distortion.k2), sd(s.distortion.p1),
                                      sd(s.distortion.p2), sd(s.distortion.k3)}}}},
          {"rms_px", c.rms_px},
          {"max_px", c.max_px},
          {"max_at", {{"view", c.views[c.max_view].name}, {"point", c.max_point + 1}}},
          {"views", views},
          {"coverage", c.coverage},
          {"warnings", c.warnings},
          {"verdict", calib::to_string(c.verdict)},
          {"message", c.message}};
}

void log_camera(const calib::CameraCalibration& c) {
  const auto& k = c.intrinsics;
  log()->info("fx {:.2f} fy {:.2f} cx {:.2f} cy {:.2f} px (+- {:.2f} {:.2f} {:.2f} {:.2f}); "
              "paper: r0 {:.2f} c0 {:.2f} fu {:.2f} fv {:.2f}",
              k.fx, k.fy, k.cx, k.cy, c.stddev.fx, c.stddev.fy, c.stddev.cx, c.stddev.cy,
              k.paper_r0(), k.paper_c0(), k.paper_fu(), k.paper_fv());
  for (const auto& v : c.views)
    log()->info("  {}: {} points, RMS {:.3f} px, max {:.3f} px{}", v.name, v.points, v.rms_px,
                v.max_px, v.outlier ? "  <- outlier" : "");
  for (const auto& w : c.warnings) log()->warn("{}", w);
  (c.verdict == calib::CalibrationVerdict::ok ? log()->info("{}", c.message)
                                              : log()->error("{}", c.message));
}

int camera_from_images(const CameraRequest& r, const Settings& settings) {
  calib::TargetSpec spec;
  if (r.target == "charuco") {
    spec.kind = calib::TargetSpec::Kind::charuco;
  } else if (r.target != "chessboard") {
    return failed({Errc::invalid_argument, "--target must be chessboard or charuco, not '" + r.target + "'"});
  }
  auto board = calib::parse_board_size(r.board);
  if (!board) return failed(board.error());
  std::tie(spec.columns, spec.rows) = *board;
  spec.square_m = r.square_m;
  spec.marker_m = r.marker_m;
  spec.dictionary = r.dictionary;
  auto files = expand_glob(r.images);
  if (!files) return failed(files.error());
  std::vector<calib::CalibrationView> views;
  std::optional<ImageSize> size;
  for (std::size_t i = 0; i < files->size(); ++i) {
    const std::string& file = (*files)[i];
    auto d = calib::detect_target(file, spec);
    if (!d) return failed(d.error());
    log()->info("[{}/{}] {}: {}", i + 1, files->size(), d->view.name,
                d->found ? fmt::format("{} corners", d->view.points.size()) : "no target found, skipped");
    if (!d->found) continue;
    if (size && (d->size.width != size->width || d->size.height != size->height)) {
      return failed({Errc::invalid_argument,
                     fmt::format("{} is {}x{} but the images before it are {}x{}; one camera mode "
                                 "per calibration",
                                 file, d->size.width, d->size.height, size->width, size->height)});
    }
    size = d->size;
    views.push_back(std::move(d->view));
  }
  if (!size) return failed({Errc::not_found, "the target was found in none of the images matching '" + r.images + "'"});
  calib::CameraCalibrationOptions options;
  options.fix_aspect = r.fix_aspect;
  if (r.distortion >= 0) options.distortion_terms = r.distortion;
  auto c = calib::calibrate_planar(views, *size, options);
  if (!c) return failed(c.error());
  log_camera(*c);
  nlohmann::json j = camera_json(*c, "planar");
  return finish(r.out, settings, c->verdict == calib::CalibrationVerdict::ok, calib::kCameraState,
                calib::camera_document(*c), j);
}

int camera_from_points(const CameraRequest& r, const Settings& settings) {
  auto scale = calib::metres_per_unit(r.units);
  if (!scale) return failed(scale.error());
  auto size = parse_size(r.size, settings);
  if (!size) return failed(size.error());
  auto points = calib::load_point_pixels(r.points, *scale);
  if (!points) return failed(points.error());
  calib::CameraCalibrationOptions options;
  options.fix_aspect = r.fix_aspect;
  options.distortion_terms = r.distortion >= 0 ? r.distortion : 0;
  auto c = calib::calibrate_single_view(*points, *size, options);
  if (!c) return failed(c.error());
  log_camera(*c);
  nlohmann::json j = camera_json(*c, "single_view");
  const Transform T_world_camera = c->views[0].T_camera_view.inverse();
  j["camera_pose_in_world"] = transform_json(T_world_camera);
  StateDocument doc = calib::camera_document(*c);
  doc.data["camera_pose_in_world"] = j["camera_pose_in_world"];
  const bool passed = c->verdict == calib::CalibrationVerdict::ok;

  // A tracked camera: its receiver's pose at this view gives the camera's mount.
  if (!r.receiver_pose.empty()) {
    auto pose = calib::load_poses(r.receiver_pose, *scale);
    if (!pose) return failed(pose.error());
    if (pose->size() != 1) {
      return failed({Errc::invalid_argument, r.receiver_pose + ": expected one pose (the camera receiver's at this view), found " +
                                                 std::to_string(pose->size())});
    }
    auto store = open_store(r.out, settings);
    if (!store) return failed(store.error());
    auto T_world_tracker = calib::load_transform(*store, calib::kTrackerToWorldState);
    if (!T_world_tracker) {
      return failed({Errc::not_found, "the camera mount needs tracker_to_world: run 'arkiosk register "
                                      "tracker ... --save' first (" + T_world_tracker.error().message + ")"});
    }
    const Transform T_camera_world = c->views[0].T_camera_view;
    auto mount = calib::calibrate_camera_mount(std::span(&T_camera_world, 1), *pose, *T_world_tracker);
    if (!mount) return failed(mount.error());
    j["camera_mount"] = transform_json(mount->T_receiver_camera);
    // The camera first: a mount is only meaningful beside the calibration it came from.
    const int rc = finish(r.out, settings, passed, calib::kCameraState, doc, j);
    if (rc != kOk || !r.out.save) return rc;
    if (auto ok = store->save(calib::kCameraMountState,
                              calib::transform_document("camera_mount", mount->T_receiver_camera,
                                                        {{"views", mount->views}, {"rms_px", c->rms_px}}));
        !ok) {
      return failed(ok.error());
    }
    log()->info("saved the camera mount to {}", store->path_of(calib::kCameraMountState).string());
    return kOk;
  }
  return finish(r.out, settings, passed, calib::kCameraState, doc, j);
}

int calibrate_camera(const CameraRequest& r, const Settings& settings) {
  if (r.images.empty() == r.points.empty()) {
    return failed({Errc::invalid_argument,
                   "give either --images GLOB (a planar target in several views) or --points FILE "
                   "(one view of known 3-D points)"});
  }
  return r.images.empty() ? camera_from_points(r, settings) : camera_from_images(r, settings);
}

// Records the pointer's receiver from the tracker while the user pivots it. Like PLUS,
// keeps a pose only when it moved 2 mm or turned 2 degrees from the last one kept, so
// holding still does not stack up identical rows.
Result<std::vector<Transform>> record_pointer(double seconds, const std::string& serial) {
  std::mutex mutex;
  std::vector<Transform> kept;
  tracker::StreamOptions options;
  options.serial = serial;
  tracker::TrackerStream stream(options, [&](const tracker::PoseReport& report, TimeNs, TimeNs) {
    const auto& pose = report.receivers[static_cast<std::size_t>(tracker::Receiver::pointer)];
    if (!pose.valid || pose.out_of_range) return;
    const std::lock_guard lock(mutex);
    if (!kept.empty()) {
      const Transform& last = kept.back();
      const double moved = (pose.T_tracker_receiver.translation() - last.translation()).norm();
      const double turned = angle_between(Quat(pose.T_tracker_receiver.linear()), Quat(last.linear()));
      if (moved < 0.002 && turned < 2.0 * std::numbers::pi / 180.0) return;
    }
    kept.push_back(pose.T_tracker_receiver);
  });
  log()->info("pivot the pointer about its tip in the divot for {:.0f} s", seconds);
  const auto start = std::chrono::steady_clock::now();
  for (int second = 1; second <= static_cast<int>(std::ceil(seconds)); ++second) {
    std::this_thread::sleep_until(start + std::chrono::duration<double>(std::min<double>(second, seconds)));
    const auto s = stream.stats();
    const std::lock_guard lock(mutex);
    log()->info("[{}/{:.0f} s] {} poses kept ({})", second, std::ceil(seconds), kept.size(),
                s.connected ? "tracking" : s.status);
  }
  stream.stop();
  if (kept.empty()) return fail(Errc::device, "no pointer poses from the tracker: " + stream.stats().status);
  return kept;
}

int calibrate_pointer(const PointerRequest& r, const Settings& settings) {
  if (r.poses.empty() == (r.live_s <= 0)) {
    return failed({Errc::invalid_argument, "give either --poses FILE or --live SECONDS (record from the tracker)"});
  }
  auto scale = calib::metres_per_unit(r.units);
  if (!scale) return failed(scale.error());
  auto poses = r.live_s > 0 ? record_pointer(r.live_s, r.serial) : calib::load_poses(r.poses, *scale);
  if (!poses) return failed(poses.error());
  calib::PivotOptions options;
  options.robust = r.robust;
  auto p = calib::calibrate_pivot(*poses, options);
  if (!p) return failed(p.error());
  const auto mm = [](const Vec3& v) { return fmt::format("({:.3f}, {:.3f}, {:.3f}) mm", 1e3 * v.x(), 1e3 * v.y(), 1e3 * v.z()); };
  log()->info("tip in the receiver's frame {}, pivot in the tracker's {}", mm(p->tip_in_receiver),
              mm(p->pivot_in_tracker));
  log()->info("RMS {:.3f} mm, mean {:.3f} mm, max {:.3f} mm; {}/{} poses kept; orientation spread {:.1f} deg",
              1e3 * p->rms_m, 1e3 * p->mean_m, 1e3 * p->max_m, p->inliers, p->total, p->spread_deg);
  const bool passed = p->verdict == calib::PivotVerdict::ok;
  (passed ? log()->info("{}", p->message) : log()->error("{}", p->message));
  nlohmann::json j = {{"tip_in_receiver_m", {p->tip_in_receiver.x(), p->tip_in_receiver.y(), p->tip_in_receiver.z()}},
                      {"pivot_in_tracker_m", {p->pivot_in_tracker.x(), p->pivot_in_tracker.y(), p->pivot_in_tracker.z()}},
                      {"rms_m", p->rms_m}, {"mean_m", p->mean_m}, {"max_m", p->max_m},
                      {"inliers", p->inliers}, {"total", p->total}, {"spread_deg", p->spread_deg},
                      {"robust", r.robust}, {"verdict", calib::to_string(p->verdict)}, {"message", p->message}};
  if (r.robust) {
    j["outliers"] = p->outliers;  // the poses left out, by their line in the recording (from 0)
    j["robust_scale_m"] = p->scale_m;
    if (!p->outliers.empty()) log()->info("outliers left out ({}): poses {}", p->outliers.size(), fmt::join(p->outliers, ", "));
  }
  return finish(r.out, settings, passed, calib::kPointerState, calib::pointer_document(*p), j);
}

}  // namespace

void add_calibration_commands(CLI::App& calibrate, CLI::App& register_,
                              const std::function<void(CLI::App*, Action)>& set_action) {
  auto camera = std::make_shared<CameraRequest>();
  auto* cam = calibrate.add_subcommand("camera", "calibrate the camera (Eq. 1): a planar target in several "
                                                 "images, or one view of known 3-D points");
  cam->add_option("--images", camera->images, "planar path: a glob of images of the target, quoted");
  cam->add_option("--board", camera->board, "chessboard: inner corners, ChArUco: squares (COLSxROWS)")->capture_default_str();
  cam->add_option("--square", camera->square_m, "the target's square side, metres")->capture_default_str();
  cam->add_option("--target", camera->target, "chessboard or charuco")->capture_default_str();
  cam->add_option("--marker", camera->marker_m, "ChArUco: the marker side, metres");
  cam->add_option("--dictionary", camera->dictionary, "ChArUco: the ArUco dictionary")->capture_default_str();
  cam->add_option("--points", camera->points, "single-view path: a file of 'x y z row col' lines");
  cam->add_option("--units", camera->units, "units of the points file's x y z: m or mm")->capture_default_str();
  cam->add_option("--size", camera->size, "single-view path: the image size WIDTHxHEIGHT (default: the configured camera)");
  cam->add_option("--receiver-pose", camera->receiver_pose,
                  "single-view path: the camera receiver's pose at this view ('x y z qx qy qz qw', "
                  "--units); gives the camera mount");
  cam->add_flag("--fix-aspect", camera->fix_aspect, "hold fx = fy");
  cam->add_option("--distortion", camera->distortion, "distortion terms: 0, 2, 3 or 5 (default 5 planar, 0 single view)")
      ->check(CLI::IsMember({0, 2, 3, 5}));
  add_output_options(cam, camera->out);
  set_action(cam, [camera](const Settings& s) { return calibrate_camera(*camera, s); });

  auto pointer = std::make_shared<PointerRequest>();
  auto* ptr = calibrate.add_subcommand("pointer", "calibrate the pointer's tip by pivoting (Eq. 2)");
  ptr->add_option("--poses", pointer->poses, "a file of 'x y z qx qy qz qw' pointer poses");
  ptr->add_option("--live", pointer->live_s, "record the pointer from the tracker for SECONDS instead")
      ->check(CLI::Range(1.0, 600.0));
  ptr->add_option("--serial", pointer->serial, "--live: which tracker, when several are attached");
  ptr->add_option("--units", pointer->units, "units of x y z: mm or m")->capture_default_str();
  ptr->add_flag("--robust", pointer->robust,
                "a fit that survives up to half the poses bad (least median of squares over triples of "
                "poses, then Ceres with a robust loss on the poses that agree); lists those left out");
  add_output_options(ptr, pointer->out);
  set_action(ptr, [pointer](const Settings& s) { return calibrate_pointer(*pointer, s); });
  calib_verbs::add_registration_commands(register_, set_action);
}

}  // namespace arkiosk::app
