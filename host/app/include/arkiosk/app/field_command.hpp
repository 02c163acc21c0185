#pragma once
// `arkiosk calibrate field`: the field-calibration menu on the box's own devices, in the
// appliance's one loop (runtime/runtime.hpp, Purpose::field_calibration). The four GPIO
// buttons ([buttons]) drive the menu (field/field.hpp), drawn over the live video on the
// configured display; the flows take the camera's frames and the tracker's pointer, and
// what the technician accepts goes into the state store. It runs until the menu is
// closed, SIGTERM/SIGINT, or --max-s, then prints a JSON summary on stdout.
//
// The test-only options --test-emulate-buttons and --test-emulate-tracker load the
// emulated GPIO chip and tracker into this process (app/test_emulation.hpp).
#include <functional>

#include <CLI/CLI.hpp>

#include "arkiosk/app/calibration_commands.hpp"  // Action

namespace arkiosk::app {

void add_field_command(CLI::App& calibrate, const std::function<void(CLI::App*, Action)>& set_action);

}  // namespace arkiosk::app
