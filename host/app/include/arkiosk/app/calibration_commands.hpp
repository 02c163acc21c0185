#pragma once
// `arkiosk calibrate camera|pointer` and `arkiosk register points|image|tracker`: the
// calibrations of host/calib from the command line. Text on stderr, --json on stdout,
// --save into the state store (only a result that passed its quality gate).
// Exit 0 ok, 1 bad input or a failed quality gate, 2 usage.
#include <functional>

#include <CLI/CLI.hpp>

#include "arkiosk/runtime/runtime.hpp"

namespace arkiosk::app {

// What the verbs take from the runtime by name (runtime/runtime.hpp).
using runtime::CameraSource;
using runtime::DisplayBackend;
using runtime::DisplayChoice;
using runtime::Settings;
using runtime::kDefaultConfigPath;
using runtime::open_camera_source;
using runtime::open_display;
using runtime::scenes_dir;
using runtime::video_path_json;
using Action = std::function<int(const Settings&)>;

// Adds the verbs under `calibrate` and `register`; `set_action` is called with the chosen
// verb's action once the command line is parsed. The options live as long as the actions.
void add_calibration_commands(CLI::App& calibrate, CLI::App& register_,
                              const std::function<void(CLI::App*, Action)>& set_action);

}  // namespace arkiosk::app
