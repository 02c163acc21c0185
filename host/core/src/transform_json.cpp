#include "arkiosk/core/transform_json.hpp"

#include <algorithm>
#include <numbers>
#include <string>

namespace arkiosk {
namespace {

nlohmann::json vec(const Vec3& v) { return {v.x(), v.y(), v.z()}; }

}  // namespace

Result<Vec3> vec3_from_json(const nlohmann::json& j, std::string_view what) {
  if (!j.is_array() || j.size() != 3 || !j[0].is_number() || !j[1].is_number() || !j[2].is_number()) {
    return fail(Errc::parse, std::string(what) + ": expected 3 numbers");
  }
  const Vec3 v(j[0].get<double>(), j[1].get<double>(), j[2].get<double>());
  if (!v.allFinite()) return fail(Errc::parse, std::string(what) + ": not finite");
  return v;
}

nlohmann::json transform_json(const Transform& T) {
  const Quat q(T.linear());
  const Eigen::AngleAxisd aa(q);
  return {{"translation_m", vec(T.translation())},
          {"quaternion_wxyz", {q.w(), q.x(), q.y(), q.z()}},
          {"rotation_deg", aa.angle() * 180.0 / std::numbers::pi},
          {"axis", vec(aa.axis())}};
}

Result<Transform> transform_from_json(const nlohmann::json& j, std::string_view what) {
  const std::string name(what);
  if (!j.is_object() || !j.contains("translation_m") || !j.contains("quaternion_wxyz")) {
    return fail(Errc::parse, name + ": expected translation_m and quaternion_wxyz");
  }
  auto t = vec3_from_json(j["translation_m"], name + ".translation_m");
  if (!t) return tl::unexpected(t.error());
  const auto& q = j["quaternion_wxyz"];
  if (!q.is_array() || q.size() != 4 ||
      !std::all_of(q.begin(), q.end(), [](const nlohmann::json& v) { return v.is_number(); })) {
    return fail(Errc::parse, name + ".quaternion_wxyz: expected 4 numbers");
  }
  auto unit = normalized_quat(q[0].get<double>(), q[1].get<double>(), q[2].get<double>(), q[3].get<double>());
  if (!unit) return fail(Errc::parse, name + ".quaternion_wxyz: " + unit.error().message);
  return make_transform(*unit, *t);
}

}  // namespace arkiosk
