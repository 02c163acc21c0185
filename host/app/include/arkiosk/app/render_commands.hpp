#pragma once
// `arkiosk render frame|depth|show`: one composed frame, or the real objects' artificial
// depth map, rendered headless from a scene file (render/scene.hpp); or the scene shown
// on a display (drivers/display: KMS, window or files) with its frame timing.
#include <functional>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "arkiosk/display/display.hpp"
#include "arkiosk/render/gl_context.hpp"
#include "arkiosk/render/video_frame.hpp"

#include "arkiosk/app/calibration_commands.hpp"  // Action

namespace arkiosk::app {

// A verb's --display, --frames-out and --video options into `choice`.
void add_display_options(CLI::App& command, DisplayChoice& choice);
// The scene composited over `frames` frames of a camera source (as `render show
// --camera`), written headless to the PNG pattern (empty: display.frames and
// display.video, as configured): the demo's picture. The virtual objects are drawn from
// the scene's camera pose; following the tracked camera is the real-time loop's job.
// Returns the timing that `render show` prints.
Result<nlohmann::json> show_over_camera(const std::string& scene, const std::string& camera, int frames,
                                        const std::string& frames_pattern, const Settings& s);

void add_render_commands(CLI::App& render, const std::function<void(CLI::App*, Action)>& set_action);

}  // namespace arkiosk::app
