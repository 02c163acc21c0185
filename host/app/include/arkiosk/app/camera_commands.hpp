#pragma once
// `arkiosk camera list` and `arkiosk camera grab`: the cameras libcamera sees, and one
// frame from a source (libcamera, or a file replayed as a camera) written as a PNG.
#include <functional>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "arkiosk/app/calibration_commands.hpp"  // Action
#include "arkiosk/camera/frame_source.hpp"
#include "arkiosk/display/display.hpp"

namespace arkiosk::app {

struct Settings;

// The camera source `name` names ("libcamera[:ID]", "file:PATH", "shm:NAME", "emulated"),
// or the configured one (camera.*) when it is empty. The render loop uses it too.
// `screen`: the display the frames go to, whose buffers libcamera's frames live in when
// camera.buffers is "display" (a command without one uses the camera's own).
Result<std::unique_ptr<camera::FrameSource>> open_camera_source(const std::string& name, const Settings& s,
                                                               const display::Display* screen = nullptr);

void add_camera_commands(CLI::App& camera, const std::function<void(CLI::App*, Action)>& set_action);

}  // namespace arkiosk::app
