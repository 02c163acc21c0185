#pragma once
// The calibration the appliance runs with, restored from the state store at start and
// after every accepted field calibration, with the scene's nominal values standing in
// for what was never calibrated. A kiosk must come up whatever the store holds: a
// missing or unreadable document is noted (and logged by the caller), never fatal.
//
//   intrinsics     the stored camera calibration when its image size is the camera's,
//                  else the scene's camera when its size is, else nominal (camera.hfov_deg)
//   tracker        the stored tracker_to_world, else the scene's rig, else identity
//   camera mount   the stored camera_mount, else the scene's rig; none: the camera is
//                  taken to stand at the scene's camera pose
//   pointer tip    the stored pointer calibration; none: manipulation is off
//   real objects   the scene's poses, with the stored object registration applied to
//                  the object it names (or world.object)
//
// A document that is there but unusable (truncated, corrupt, invalid values) is set
// aside and its last good version put back (StateStore::set_aside), and that is loaded
// instead; each time this happens it is an incident, for the log and the screen. A
// document refused for its permissions is left where it is.
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "arkiosk/core/camera.hpp"
#include "arkiosk/core/state_store.hpp"
#include "arkiosk/core/transform.hpp"
#include "arkiosk/render/scene.hpp"

namespace arkiosk::app {

struct CalibrationState {
  Intrinsics intrinsics;
  Transform T_world_tracker = Transform::Identity();
  std::optional<Transform> T_rcv_camera;  // the camera's receiver to the camera
  std::optional<Vec3> tip_in_receiver;    // the pointer's tip
  std::vector<Transform> T_world_real;    // one per scene.real, in its order
  // One line per item, where it came from: "camera: stored (RMS 0.12 px)",
  // "pointer: not calibrated (manipulation off)", ...
  std::vector<std::string> notes;
  // The same for programs (the event stream): item -> "stored", "scene" (the scene's
  // camera, rig or poses), "nominal" (intrinsics), "world" (the tracker's frame is the
  // world's) or "none" (no pointer; no camera mount).
  nlohmann::json sources = nlohmann::json::object();
  bool all_stored = false;  // every item came from the store
  struct Incident {
    std::string log;     // "camera.json was unusable (why): set aside as ...; ... put back"
    std::string screen;  // "camera.json was unusable: set aside, its last good version in use"
  };
  std::vector<Incident> incidents;  // one per document set aside
};

// `object` is the real object a stored registration without a name belongs to (empty:
// the scene's first).
CalibrationState restore_calibration(const StateStore& store, const render::Scene& scene, ImageSize camera_size,
                                     double nominal_hfov_deg, const std::string& object);

// The nominal pinhole for an uncalibrated camera: this horizontal field of view, square
// pixels, the principal point at the image centre.
Intrinsics nominal_intrinsics(ImageSize size, double hfov_deg);

}  // namespace arkiosk::app
