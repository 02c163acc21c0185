#pragma once
// `arkiosk drop`: one virtual object of a scene let go under simulated gravity (paper,
// 6.2) until it rests on the real surfaces, against the depth map (a file, the scene's,
// or the registered models' artificial one) or against the registered models themselves
// (FCL). It prints the resting pose, the contacts, the steps, the time and why it
// stopped; --json on stdout. Exit 0 when settling ran (whatever stopped it), 1 on bad
// input, 2 on usage.
#include <array>
#include <functional>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "arkiosk/app/calibration_commands.hpp"  // Action
#include "arkiosk/core/depth.hpp"
#include "arkiosk/physics/gravity.hpp"
#include "arkiosk/physics/point_set.hpp"
#include "arkiosk/render/scene.hpp"

namespace arkiosk::app {

struct Settings;

// What a falling object collides with: the depth map, or the registered real models (FCL).
enum class DropWorld { depth, model };
inline constexpr EnumName<DropWorld> kDropWorldNames[] = {
    {DropWorld::depth, "depth", "Depth map"},
    {DropWorld::model, "model", "Models"},
};
constexpr std::span<const EnumName<DropWorld>> enum_names(DropWorld) { return kDropWorldNames; }

struct DropRequest {
  std::string object;
  DropWorld world = DropWorld::depth;
  physics::PointSet::Kind points = physics::PointSet::Kind::hierarchy;  // the depth world's test points
  physics::DepthCollisionOptions collision;                             // the depth world's test
  physics::GravityOptions gravity;                                      // gravity_screen, steps, limits
  std::optional<Transform> T_world_start;  // default: the object's pose in the scene
};

struct DropOutcome {
  physics::SettleResult result;
  Transform T_world_start = Transform::Identity();
  Transform T_world_rest = Transform::Identity();
  std::array<Vec3, 3> contacts_world{};
  Vec3 gravity_world = Vec3::Zero();
  std::string world;        // what it settled against, for people
  std::size_t points = 0;   // test points (depth) or triangles (model)
};

// The request the configuration makes ([physics], [gravity]: the world's down carried
// into the scene camera's axes when gravity.frame is world); its object is for the caller.
Result<DropRequest> drop_request(const render::Scene& scene, const Settings& settings);
// `depth` is the map from the scene's camera, needed for DropWorld::depth.
Result<DropOutcome> drop_object(const render::Scene& scene, const DropRequest& request, const DepthMap* depth);

nlohmann::json drop_json(const DropOutcome& outcome, const DropRequest& request);

// Every virtual object of a scene (a file or a scene's name) dropped from where the
// scene puts it, on its depth map, with the configured collision test and gravity (or
// `gravity_world`, in the scene's world frame), at most 5000 steps each, each logged;
// the outcomes as JSON, by object.
Result<nlohmann::json> drop_all(const std::string& scene, const Settings& settings,
                                const std::optional<Vec3>& gravity_world = std::nullopt);

void add_drop_command(CLI::App& app, const std::function<void(CLI::App*, Action)>& set_action);

}  // namespace arkiosk::app
