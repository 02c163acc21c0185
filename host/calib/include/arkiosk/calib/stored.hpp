#pragma once
// Calibration results in the state store (core/state_store.hpp), one document each:
//
//   name              kind                  holds
//   camera            camera_calibration    intrinsics, image size, RMS, deviations
//   pointer           pointer_calibration   the tip in the pointer receiver's frame
//   tracker_to_world  tracker_to_world      T_world_tracker, FRE
//   camera_mount      camera_mount          T_receiver_camera of the camera's receiver
//   object            object_registration   T_world_model of the registered real object
//
// Positions are metres, rotations quaternions (w x y z) plus an angle-axis in degrees
// for people. The verbs save only a result that passed its quality gate, so a failed
// calibration never replaces the stored one (and the store's save is atomic).
#include <string_view>

#include <nlohmann/json.hpp>

#include "arkiosk/calib/camera_calibration.hpp"
#include "arkiosk/calib/input_files.hpp"
#include "arkiosk/calib/pivot.hpp"
#include "arkiosk/core/error.hpp"
#include "arkiosk/core/state_store.hpp"
#include "arkiosk/core/transform.hpp"
#include "arkiosk/core/transform_json.hpp"  // transform_json(), as these documents use it

namespace arkiosk::calib {

inline constexpr std::string_view kCameraState = "camera";
inline constexpr std::string_view kPointerState = "pointer";
inline constexpr std::string_view kTrackerToWorldState = "tracker_to_world";
inline constexpr std::string_view kCameraMountState = "camera_mount";
inline constexpr std::string_view kObjectState = "object";

// {"fx", "fy", "cx", "cy", "width", "height", "distortion": [...], and the paper's
//  "r0", "c0", "fu", "fv"}: what parse_intrinsics() reads back.
nlohmann::json intrinsics_json(const Intrinsics& k, ImageSize size);

StateDocument camera_document(const CameraCalibration& c);
StateDocument pointer_document(const PivotResult& p);
// A stored transform (tracker_to_world, camera_mount, object) with its quality figures.
StateDocument transform_document(std::string_view kind, const Transform& T, nlohmann::json quality);

Result<CameraIntrinsics> load_camera(const StateStore& store);
Result<Vec3> load_pointer_tip(const StateStore& store);
Result<Transform> load_transform(const StateStore& store, std::string_view name);

}  // namespace arkiosk::calib
