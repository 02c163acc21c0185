#pragma once
// `arkiosk render frame|depth|show`: one composed frame, or the real objects' artificial
// depth map, rendered headless from a scene file (render/scene.hpp); or the scene shown
// on a display (drivers/display: KMS, window or files) with its frame timing.
#include <functional>

#include <CLI/CLI.hpp>

#include "arkiosk/app/calibration_commands.hpp"  // Action

namespace arkiosk::app {

void add_render_commands(CLI::App& render, const std::function<void(CLI::App*, Action)>& set_action);

}  // namespace arkiosk::app
