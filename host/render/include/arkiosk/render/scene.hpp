#pragma once
// The scene description (JSON, versioned) that `arkiosk render` draws: the camera, the
// registered real objects and the virtual objects, each with its pose in the world, and
// optionally a camera image and a depth map. Later issues extend it.
//
//   {"arkiosk_scene": 1,
//    "camera": {"fx", "fy", "cx", "cy", "width", "height", "pose_in_world": TRANSFORM},
//    "clip": {"near_m": 0.1, "far_m": 10},                       (optional)
//    "video": "frame.png", "depth_map": "depth.png",             (optional, relative paths)
//    "real": [OBJECT...], "virtual": [OBJECT...]}
//   OBJECT: {"name": "table", "mesh": MESH, "pose_in_world": TRANSFORM, "colour": [r, g, b],
//            "material": "plain" | "wood" | "tiles" | "plaster" | "fabric",     (name, colour, material optional)
//            "tracked_by": {"receiver": "object", "object_in_receiver": TRANSFORM}}
//   tracked_by (real objects only, needs "rig"): the object carries the tracker's object
//   receiver, fixed to it by T_rcv_object, and moves with it; pose_in_world is its
//   registered pose, used until the tracker reports one.
//   MESH:   {"box": [x, y, z]} | {"sphere": r} | {"obj": "file.obj", "units": "mm"}
//           | {"gltf": "file.glb"}  (glTF 2.0, .gltf or .glb: PBR materials; render/gltf.hpp)
//           | {"parts": [{"box" | "sphere": ..., "at": [x, y, z]}, ...]}  (boxes and spheres placed in the object)
//   "landmarks": [{"name": "table corner", "world": [x, y, z]}, ...]  (optional: registration points)
//   "trajectories": {"pointer": "pivot.json", ...}  (optional: what the emulated tracker plays)
// TRANSFORM is core/transform_json.hpp's; pose_in_world is T_world_object (T_world_camera
// for the camera). Metres throughout.
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "arkiosk/core/camera.hpp"
#include "arkiosk/core/error.hpp"
#include "arkiosk/core/gl_projection.hpp"
#include "arkiosk/render/gltf.hpp"
#include "arkiosk/render/mesh.hpp"

namespace arkiosk::render {

struct SceneObject {
  std::string name;
  Mesh mesh;
  Transform T_world_object = Transform::Identity();
  Vec3 colour = Vec3(0.8, 0.8, 0.8);
  Material material = Material::plain;
  // A real object carrying the tracker's object receiver: its pose in the world is
  // T_world_tracker * T_tracker_rcv(t) * T_rcv_object, the receiver's pose at time t.
  std::optional<Transform> T_rcv_object;
  // A glTF model's materials and textures (mesh holds its geometry); null for the
  // procedural and OBJ meshes, which keep colour and material.
  std::shared_ptr<const PbrLook> look;
};

// Where a tracked real object is when its receiver is at T_tracker_rcv.
inline Transform tracked_pose(const Transform& T_world_tracker, const Transform& T_tracker_rcv,
                              const Transform& T_rcv_object) {
  return T_world_tracker * T_tracker_rcv * T_rcv_object;
}

struct Landmark {
  std::string name;
  Vec3 p_world;
};

// How the tracker sees this world: its transmitter bolted in the room and the camera on
// its receiver. The emulated camera rides on the camera receiver of `trajectory`;
// calibration (the paper's Eq. 3 and the hand-eye step) has to find these two again.
struct TrackerRig {
  Transform T_world_tracker = Transform::Identity();
  Transform T_rcv_camera = Transform::Identity();
  std::filesystem::path trajectory;  // resolved against the scene's folder
};

struct Scene {
  static constexpr int kVersion = 1;
  Intrinsics intrinsics;
  ImageSize size;
  ClipRange clip{0.1, 10.0};
  Transform T_world_camera = Transform::Identity();
  std::optional<std::filesystem::path> video, depth_map;  // resolved against the file's folder
  std::vector<SceneObject> real, virtual_objects;
  std::vector<Landmark> landmarks;
  std::vector<std::pair<std::string, std::filesystem::path>> trajectories;  // resolved against the folder
  std::optional<TrackerRig> rig;
};

// `source` names the input in messages; relative paths resolve against `base_dir`.
Result<Scene> parse_scene(std::string_view text, std::string_view source,
                          const std::filesystem::path& base_dir);
Result<Scene> load_scene(const std::filesystem::path& path);
// A scene file, or the name of one of the paper's scenes (table, doorway, wall): looked
// for in $ARKIOSK_SCENES (test builds only), the installed /usr/share/arkiosk/scenes, then `fallback_dir`
// (a build that is not installed passes its source tree's hil/scenes).
Result<Scene> load_named_scene(const std::string& name_or_path, const std::filesystem::path& fallback_dir = {});

}  // namespace arkiosk::render
