#pragma once
// `arkiosk drop`: one virtual object of a scene let go under simulated gravity (paper,
// 6.2) until it rests on the real surfaces, against the depth map (a file, the scene's,
// or the registered models' artificial one) or against the registered models themselves
// (FCL). It prints the resting pose, the contacts, the steps, the time and why it
// stopped; --json on stdout. Exit 0 when settling ran (whatever stopped it), 1 on bad
// input, 2 on usage.
#include <functional>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "arkiosk/app/calibration_commands.hpp"  // Action
#include "arkiosk/control/control.hpp"
#include "arkiosk/render/scene.hpp"

namespace arkiosk::app {

using control::DropOutcome;
using control::DropRequest;
using control::DropWorld;

// Every virtual object of a scene (a file or a scene's name) dropped from where the
// scene puts it, on its depth map, with the configured collision test and gravity (or
// `gravity_world`, in the scene's world frame), at most 5000 steps each, each logged;
// the outcomes as JSON, by object.
Result<nlohmann::json> drop_all(const std::string& scene, const Settings& settings,
                                const std::optional<Vec3>& gravity_world = std::nullopt);

void add_drop_command(CLI::App& app, const std::function<void(CLI::App*, Action)>& set_action);

}  // namespace arkiosk::app
