#pragma once
// `arkiosk run`: the appliance, the box's main program (paper, Fig. 2's whole loop),
// on the configured devices until SIGTERM or SIGINT. The loop is host/runtime's
// (runtime/runtime.hpp, run_appliance); this verb gives it its options. The test-only
// options load the emulated GPIO chip (and a tracker) into this process, as for
// `calibrate field` (app/test_emulation.hpp).
#include <functional>

#include <CLI/CLI.hpp>

#include "arkiosk/app/calibration_commands.hpp"  // Action
#include "arkiosk/app/test_emulation.hpp"

namespace arkiosk::app {

// The appliance's loop (`run`, `calibrate field`) with the test-only emulation the
// options asked for started first, and dropped after the drivers close; a failed start
// is logged under `module`, and returns 1.
int run_appliance_emulated(runtime::ApplianceRequest request, const TestEmulation& emulation, const Settings& s,
                           const char* module);

void add_run_command(CLI::App& app, const std::function<void(CLI::App*, Action)>& set_action);

}  // namespace arkiosk::app
