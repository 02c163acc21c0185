#pragma once
// `arkiosk calibrate field`: the field-calibration menu on the box's own devices. The
// four GPIO buttons ([buttons]) drive the menu (app/menu.hpp), drawn over the live video
// (app/menu_drawing.hpp) on the configured display; the flows (app/field_calibration.hpp)
// take the camera's frames and the tracker's pointer, and what the technician accepts
// goes into the state store. It runs until the menu is closed, SIGTERM/SIGINT, or
// --max-s, then prints a JSON summary on stdout.
//
// The test-only options --test-emulate-buttons and --test-emulate-tracker load the
// emulated GPIO chip and tracker into this process (app/test_emulation.hpp).
#include <functional>
#include <string>

#include <CLI/CLI.hpp>

#include "arkiosk/app/calibration_commands.hpp"  // Action
#include "arkiosk/app/field_calibration.hpp"
#include "arkiosk/render/scene.hpp"

namespace arkiosk::app {

struct Settings;

// The scene's real object by name (the first one for an empty name); null when none.
const render::SceneObject* real_object(const render::Scene& scene, const std::string& name);

// The flows' setup from the configuration ([field], state.dir) and the scene: the
// landmarks of `object`'s model (the scene's world landmarks carried into the model's
// frame by its nominal pose), the chessboard ("9x6" inner corners, square in metres),
// and the tracker's place in the room (stored, else the scene's rig). Fails naming a
// missing object, a bad board, or the store.
Result<FieldCalibrationSetup> field_setup(const Settings& s, const render::Scene& scene, const std::string& object,
                                          const std::string& board, double square_m);

void add_field_command(CLI::App& calibrate, const std::function<void(CLI::App*, Action)>& set_action);

}  // namespace arkiosk::app
