#include "arkiosk/calib/stored.hpp"

#include <cmath>

#include <fmt/format.h>

namespace arkiosk::calib {
namespace {

constexpr int kSchema = 1;

nlohmann::json vec(const Vec3& v) { return {v.x(), v.y(), v.z()}; }

}  // namespace

nlohmann::json intrinsics_json(const Intrinsics& k, ImageSize size) {
  const auto& d = k.distortion;
  return {{"fx", k.fx}, {"fy", k.fy}, {"cx", k.cx}, {"cy", k.cy},
          {"width", size.width}, {"height", size.height},
          {"distortion", {d.k1, d.k2, d.p1, d.p2, d.k3}},
          {"r0", k.paper_r0()}, {"c0", k.paper_c0()}, {"fu", k.paper_fu()}, {"fv", k.paper_fv()}};
}

StateDocument camera_document(const CameraCalibration& c) {
  StateDocument doc;
  doc.kind = "camera_calibration";
  doc.schema = kSchema;
  doc.data = {{"intrinsics", intrinsics_json(c.intrinsics, c.size)},
              {"stddev", {{"fx", c.stddev.fx}, {"fy", c.stddev.fy}, {"cx", c.stddev.cx}, {"cy", c.stddev.cy}}},
              {"rms_px", c.rms_px},
              {"max_px", c.max_px},
              {"views", c.views.size()}};
  // JSON has no NaN: a deviation that was not determined is stored as null.
  for (auto& [key, value] : doc.data["stddev"].items())
    if (value.is_number() && !std::isfinite(value.get<double>())) value = nullptr;
  return doc;
}

StateDocument pointer_document(const PivotResult& p) {
  StateDocument doc;
  doc.kind = "pointer_calibration";
  doc.schema = kSchema;
  doc.data = {{"tip_in_receiver_m", vec(p.tip_in_receiver)},
              {"pivot_in_tracker_m", vec(p.pivot_in_tracker)},
              {"rms_m", p.rms_m},
              {"inliers", p.inliers},
              {"total", p.total}};
  return doc;
}

StateDocument transform_document(std::string_view kind, const Transform& T, nlohmann::json quality) {
  StateDocument doc;
  doc.kind = std::string(kind);
  doc.schema = kSchema;
  doc.data = {{"transform", transform_json(T)}, {"quality", std::move(quality)}};
  return doc;
}

Result<CameraIntrinsics> load_camera(const StateStore& store) {
  auto doc = store.load(kCameraState, "camera_calibration");
  if (!doc) return tl::unexpected(doc.error());
  return parse_intrinsics(doc->data.dump(), store.path_of(kCameraState).string());
}

Result<Vec3> load_pointer_tip(const StateStore& store) {
  auto doc = store.load(kPointerState, "pointer_calibration");
  if (!doc) return tl::unexpected(doc.error());
  if (!doc->data.contains("tip_in_receiver_m")) {
    return fail(Errc::parse, store.path_of(kPointerState).string() + ": no tip_in_receiver_m");
  }
  return vec3_from_json(doc->data["tip_in_receiver_m"], store.path_of(kPointerState).string());
}

Result<Transform> load_transform(const StateStore& store, std::string_view name) {
  const std::string kind = name == kObjectState ? "object_registration" : std::string(name);
  auto doc = store.load(name, kind);
  if (!doc) return tl::unexpected(doc.error());
  if (!doc->data.contains("transform")) {
    return fail(Errc::parse, store.path_of(name).string() + ": no transform");
  }
  return transform_from_json(doc->data["transform"], store.path_of(name).string());
}

}  // namespace arkiosk::calib
