#pragma once
// Rigid transforms in JSON, as every arkiosk file writes them (state store, scenes):
//   {"translation_m": [x, y, z], "quaternion_wxyz": [w, x, y, z],
//    "rotation_deg": angle, "axis": [x, y, z]}
// The last two are for people; reading uses translation and quaternion only.
#include <string_view>

#include <nlohmann/json.hpp>

#include "arkiosk/core/error.hpp"
#include "arkiosk/core/transform.hpp"

namespace arkiosk {

nlohmann::json transform_json(const Transform& T);

// Fails (parse) naming `what` unless both fields are there, finite, and the quaternion
// has a length to normalise.
Result<Transform> transform_from_json(const nlohmann::json& j, std::string_view what);

// [x, y, z] of finite numbers.
Result<Vec3> vec3_from_json(const nlohmann::json& j, std::string_view what);

}  // namespace arkiosk
