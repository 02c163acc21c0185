#pragma once
// A scene (render/scene.hpp) seen by host/physics: the virtual objects' meshes as test
// points and triangle meshes, the registered real objects as FCL models, and the depth
// map the depth-based test reads (a file, the scene's own, or the registered models'
// artificial depth map, rendered headless as in the paper's section 4.2). physics cannot
// use render, so the conversion lives here.
#include <filesystem>
#include <optional>
#include <string_view>
#include <vector>

#include "arkiosk/core/depth.hpp"
#include "arkiosk/core/error.hpp"
#include "arkiosk/physics/model_world.hpp"
#include "arkiosk/physics/point_set.hpp"
#include "arkiosk/render/scene.hpp"

namespace arkiosk::app {

std::vector<physics::Vec3f> vertices_of(const render::Mesh& mesh);
physics::TriangleMesh triangle_mesh_of(const render::Mesh& mesh);
std::vector<physics::RealModel> real_models_of(const render::Scene& scene);
// The centre of mass of the mesh's volume (uniform density) when it encloses one, else
// its bounding box's centre: the lever of gravity's torque.
Vec3 centroid_of(const render::Mesh& mesh);

// The virtual object by name; the error lists the names there are.
Result<const render::SceneObject*> find_virtual(const render::Scene& scene, std::string_view name);

Result<physics::PointSet> point_set_of(const render::Mesh& mesh, physics::PointSet::Kind kind);

// The depth map from the scene's camera: `file` when given, else the scene's
// "depth_map", else the real objects' artificial one rendered on a headless GL context
// of its own (so call it from a thread with no other context current). `how` says which.
Result<DepthMap> scene_depth_map(const render::Scene& scene, const std::optional<std::filesystem::path>& file,
                                 std::string* how = nullptr);

}  // namespace arkiosk::app
