// `arkiosk register points|image|tracker`: a real object (Eq. 3, or PnP on clicked
// landmarks) or the tracker registered to the world.
#include <algorithm>
#include <cmath>
#include <memory>

#include <fmt/format.h>

#include "calib_output.hpp"
#include "arkiosk/calib/image_registration.hpp"
#include "arkiosk/calib/input_files.hpp"
#include "arkiosk/calib/point_registration.hpp"
#include "arkiosk/calib/stored.hpp"
#include "arkiosk/calib/tracker_chain.hpp"
#include "arkiosk/core/transform_json.hpp"

namespace arkiosk::app::calib_verbs {
namespace {

struct RegisterPointsRequest {
  Output out;
  std::string model, world, targets, units = "m";
  double robust_loss_mm = 0;
  bool robust = false;
};

struct RegisterImageRequest {
  Output out;
  std::string model, pixels, intrinsics, units = "m";
};

struct RegisterTrackerRequest {
  Output out;
  std::string poses, world, units = "mm", world_units = "m";
  bool robust = false;
};

nlohmann::json registration_json(const calib::PointRegistration& reg) {
  nlohmann::json targets = nlohmann::json::array();
  for (const auto& t : reg.targets)
    targets.push_back({{"model_m", {t.target_model.x(), t.target_model.y(), t.target_model.z()}},
                       {"world_m", {t.target_world.x(), t.target_world.y(), t.target_world.z()}},
                       {"tre_m", t.tre_m}});
  return {{"transform", transform_json(reg.T_world_model)},
          {"fre_m", reg.fre_m},
          {"fle_m", reg.fle_m},
          {"residuals_m", reg.residual_m},
          {"outliers", reg.outliers},  // robust: the landmarks left out, by their line in the files (from 0)
          {"max_left_out", reg.max_left_out},
          {"targets", targets},
          {"verdict", calib::to_string(reg.verdict)},
          {"message", reg.message}};
}

void log_registration(const calib::PointRegistration& reg) {
  for (std::size_t i = 0; i < reg.residual_m.size(); ++i) {
    const bool left_out = std::find(reg.outliers.begin(), reg.outliers.end(), i) != reg.outliers.end();
    log()->info("  landmark {}: {:.3f} mm{}", i + 1, 1e3 * reg.residual_m[i], left_out ? " (left out)" : "");
  }
  for (const auto& t : reg.targets)
    log()->info("  target ({:.4f}, {:.4f}, {:.4f}) m: expected TRE {:.3f} mm", t.target_model.x(),
                t.target_model.y(), t.target_model.z(), 1e3 * t.tre_m);
  (reg.verdict == calib::RegistrationVerdict::ok ? log()->info("{}", reg.message)
                                                 : log()->error("{}", reg.message));
}

int register_points(const RegisterPointsRequest& r, const Settings& settings) {
  auto scale = calib::metres_per_unit(r.units);
  if (!scale) return failed(scale.error());
  auto model = calib::load_points(r.model, *scale);
  if (!model) return failed(model.error());
  auto world = calib::load_points(r.world, *scale);
  if (!world) return failed(world.error());
  std::vector<Vec3> targets;
  if (!r.targets.empty()) {
    auto t = calib::load_points(r.targets, *scale);
    if (!t) return failed(t.error());
    targets = *t;
  }
  calib::PointRegistrationOptions options;
  options.robust_loss_m = r.robust_loss_mm * 1e-3;
  options.robust = r.robust;
  auto reg = calib::register_points(*model, *world, targets, options);
  if (!reg) return failed(reg.error());
  log_registration(*reg);
  nlohmann::json j = registration_json(*reg);
  const bool passed = reg->verdict == calib::RegistrationVerdict::ok;
  return finish(r.out, settings, passed, calib::kObjectState,
                calib::transform_document("object_registration", reg->T_world_model,
                                          {{"method", "points"}, {"fre_m", reg->fre_m}, {"left_out", reg->outliers}}),
                j);
}

// The object in the world, for --save: it needs the camera's world pose (the stored
// single-view calibration's), and the clicks must use that calibration's intrinsics.
Result<StateDocument> object_in_world(const RegisterImageRequest& r, const Settings& settings, const Intrinsics& used,
                                      const calib::PoseCandidate& pose, nlohmann::json& j) {
  auto store = open_store(r.out, settings);
  if (!store) return tl::unexpected(store.error());
  auto cam = store->load(calib::kCameraState, "camera_calibration");
  if (!cam || !cam->data.contains("camera_pose_in_world"))
    return fail(Errc::not_found, "saving the object needs the camera's pose in the world: "
                                 "calibrate the camera with --points ... --save first");
  auto stored = calib::load_camera(*store);
  if (!stored) return tl::unexpected(stored.error());
  const Intrinsics& a = stored->intrinsics;
  if (std::abs(a.fx - used.fx) > 1e-6 || std::abs(a.fy - used.fy) > 1e-6 || std::abs(a.cx - used.cx) > 1e-6 ||
      std::abs(a.cy - used.cy) > 1e-6)
    return fail(Errc::invalid_argument, r.intrinsics + " is not the stored camera calibration (" +
                                            store->path_of(calib::kCameraState).string() +
                                            ") whose world pose the object would take; pass that file as --intrinsics");
  auto T_world_camera = transform_from_json(cam->data["camera_pose_in_world"], "camera_pose_in_world");
  if (!T_world_camera) return tl::unexpected(T_world_camera.error());
  const Transform T_world_model = *T_world_camera * pose.T_camera_model;
  j["object_in_world"] = transform_json(T_world_model);
  return calib::transform_document("object_registration", T_world_model, {{"method", "image"}, {"rms_px", pose.rms_px}});
}

int register_image(const RegisterImageRequest& r, const Settings& settings) {
  auto scale = calib::metres_per_unit(r.units);
  if (!scale) return failed(scale.error());
  auto intrinsics = calib::load_intrinsics(r.intrinsics);
  if (!intrinsics) return failed(intrinsics.error());
  auto camera = CameraModel::create(intrinsics->intrinsics, intrinsics->size);
  if (!camera) return failed(camera.error());
  auto model = calib::load_points(r.model, *scale);
  if (!model) return failed(model.error());
  auto pixels = calib::load_pixels(r.pixels);
  if (!pixels) return failed(pixels.error());
  if (model->size() != pixels->size()) {
    return failed({Errc::invalid_argument,
                   fmt::format("mismatched landmarks: {} has {} points but {} has {} pixels", r.model,
                               model->size(), r.pixels, pixels->size())});
  }
  std::vector<calib::PointPixel> landmarks;
  for (std::size_t i = 0; i < model->size(); ++i) landmarks.push_back({(*model)[i], (*pixels)[i]});
  auto reg = calib::register_image(landmarks, *camera);
  if (!reg) return failed(reg.error());
  nlohmann::json candidates = nlohmann::json::array();
  for (std::size_t i = 0; i < reg->candidates.size(); ++i) {
    const auto& c = reg->candidates[i];
    candidates.push_back({{"transform", transform_json(c.T_camera_model)},
                          {"rms_px", c.rms_px}, {"max_px", c.max_px}});
    log()->info("pose {}: RMS {:.3f} px, max {:.3f} px, model at ({:.4f}, {:.4f}, {:.4f}) m in the camera",
                i + 1, c.rms_px, c.max_px, c.T_camera_model.translation().x(),
                c.T_camera_model.translation().y(), c.T_camera_model.translation().z());
  }
  const bool passed = reg->verdict == calib::RegistrationVerdict::ok;
  (passed ? log()->info("{}", reg->message) : log()->error("{}", reg->message));
  nlohmann::json j = {{"planar", reg->planar}, {"ambiguous", reg->ambiguous},
                      {"candidates", candidates}, {"verdict", calib::to_string(reg->verdict)},
                      {"message", reg->message}};
  if (!r.out.save || !passed) return finish(r.out, settings, passed, calib::kObjectState, StateDocument{}, j);
  if (reg->ambiguous) {
    log()->error("not saved: the planar landmarks leave two poses that fit about as well; add a "
                 "landmark off their plane");
    print(r.out, j);
    return kFailed;
  }
  auto doc = object_in_world(r, settings, intrinsics->intrinsics, reg->candidates.front(), j);
  if (!doc) return failed(doc.error());
  return finish(r.out, settings, passed, calib::kObjectState, *doc, j);
}

int register_tracker(const RegisterTrackerRequest& r, const Settings& settings) {
  auto pose_scale = calib::metres_per_unit(r.units);
  if (!pose_scale) return failed(pose_scale.error());
  auto world_scale = calib::metres_per_unit(r.world_units);
  if (!world_scale) return failed(world_scale.error());
  auto store = open_store(r.out, settings);
  if (!store) return failed(store.error());
  auto tip = calib::load_pointer_tip(*store);
  if (!tip) {
    return failed({Errc::not_found, "registering the tracker needs the pointer's tip: run 'arkiosk "
                                    "calibrate pointer ... --save' first (" + tip.error().message + ")"});
  }
  auto poses = calib::load_poses(r.poses, *pose_scale);
  if (!poses) return failed(poses.error());
  auto world = calib::load_points(r.world, *world_scale);
  if (!world) return failed(world.error());
  calib::PointRegistrationOptions options;
  options.robust = r.robust;
  auto reg = calib::register_tracker_to_world(*poses, *tip, *world, options);
  if (!reg) return failed(reg.error());
  log_registration(*reg);
  nlohmann::json j = registration_json(*reg);
  return finish(r.out, settings, reg->verdict == calib::RegistrationVerdict::ok,
                calib::kTrackerToWorldState,
                calib::transform_document("tracker_to_world", reg->T_world_model,
                                          {{"fre_m", reg->fre_m}, {"left_out", reg->outliers}}),
                j);
}

}  // namespace

void add_registration_commands(CLI::App& register_, const std::function<void(CLI::App*, Action)>& set_action) {
  auto points = std::make_shared<RegisterPointsRequest>();
  auto* pts = register_.add_subcommand("points", "register a real object from landmark pairs (Eq. 3)");
  pts->add_option("--model", points->model, "the landmarks in the model's frame, 'x y z' lines")->required();
  pts->add_option("--world", points->world, "the same landmarks measured in the world, same order")->required();
  pts->add_option("--targets", points->targets, "points of interest in the model's frame: their expected TRE");
  pts->add_option("--units", points->units, "units of every file: m or mm")->capture_default_str();
  pts->add_option("--robust-loss", points->robust_loss_mm, "a Huber loss of this scale, mm (0: least squares)");
  pts->add_flag("--robust", points->robust, "name and leave out wrong landmarks (up to N/2 - 2 of N, from 6)");
  add_output_options(pts, points->out);
  set_action(pts, [points](const Settings& s) { return register_points(*points, s); });

  auto image = std::make_shared<RegisterImageRequest>();
  auto* img = register_.add_subcommand("image", "register a real object from landmarks clicked in the image (PnP)");
  img->add_option("--model", image->model, "the landmarks in the model's frame, 'x y z' lines")->required();
  img->add_option("--pixels", image->pixels, "where they were clicked, 'row col' lines, same order")->required();
  img->add_option("--intrinsics", image->intrinsics, "the camera: JSON from 'calibrate camera --json' or the state store")->required();
  img->add_option("--units", image->units, "units of the model file: m or mm")->capture_default_str();
  add_output_options(img, image->out);
  set_action(img, [image](const Settings& s) { return register_image(*image, s); });

  auto tracker = std::make_shared<RegisterTrackerRequest>();
  auto* trk = register_.add_subcommand("tracker", "register the tracker to the world: the pointer touches known world landmarks");
  trk->add_option("--poses", tracker->poses, "the pointer's pose at each touch, 'x y z qx qy qz qw' lines")->required();
  trk->add_option("--world", tracker->world, "the touched landmarks' world positions, 'x y z' lines, same order")->required();
  trk->add_option("--units", tracker->units, "units of the poses: mm or m")->capture_default_str();
  trk->add_option("--world-units", tracker->world_units, "units of the world file: m or mm")->capture_default_str();
  trk->add_flag("--robust", tracker->robust, "name and leave out wrong touches (up to N/2 - 2 of N, from 6)");
  add_output_options(trk, tracker->out);
  set_action(trk, [tracker](const Settings& s) { return register_tracker(*tracker, s); });
}

}  // namespace arkiosk::app::calib_verbs
