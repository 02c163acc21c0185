#pragma once
// `arkiosk camera list` and `arkiosk camera grab`: the cameras libcamera sees, and one
// frame from a source (libcamera, or a file replayed as a camera) written as a PNG.
#include <functional>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "arkiosk/app/calibration_commands.hpp"  // Action

namespace arkiosk::app {

void add_camera_commands(CLI::App& camera, const std::function<void(CLI::App*, Action)>& set_action);

}  // namespace arkiosk::app
