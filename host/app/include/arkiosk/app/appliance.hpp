#pragma once
// `arkiosk run`: the appliance, the box's main program (paper, Fig. 2's whole loop).
//
//   devices       the camera (camera.*), the tracker (the USB tracker; its reader thread
//                 reconnects by itself) and the buttons ([buttons]). A device missing at
//                 start, or lost later, is named on screen and looked for again every
//                 appliance.retry_s (app/device_watch.hpp); the appliance keeps running.
//   calibration   restored from the state store (app/calibration_state.hpp) at start,
//                 and again after every accepted field calibration, restore or reset.
//   real-time     the pointer moves one virtual object (world.manipulate) through the
//   loop          real-time loop (control/control.hpp), collision-checked against the
//                 registered models' depth map, falling when let go; off until the
//                 pointer is calibrated.
//   render loop   each camera frame: the camera's pose from the tracker's camera
//                 receiver at the frame's time (else the scene's camera pose), the
//                 registered real models into the depth buffer (model-based) or their
//                 depth map re-rendered from this pose (depth-based), the virtual
//                 objects, the field menu (app/menu.hpp) over it, and what is missing.
//   menu          the field flows (app/field_calibration.hpp); Drop objects lets every
//                 other virtual object fall to rest (paper, 6.2); the occlusion and output
//                 modes take effect at once and are kept in the state store.
//   status        a log line every appliance.status_interval_s.
//   stop          SIGTERM or SIGINT: the loop ends within a frame, the threads stop, and
//                 the process exits 0. Every document is written (atomically) when it is
//                 accepted, so nothing is pending at a stop.
//
// The test-only options load the emulated GPIO chip (and a tracker) into this process,
// as for `calibrate field` (app/test_emulation.hpp).
#include <functional>

#include <CLI/CLI.hpp>

#include "arkiosk/app/calibration_commands.hpp"  // Action

namespace arkiosk::app {

void add_run_command(CLI::App& app, const std::function<void(CLI::App*, Action)>& set_action);

}  // namespace arkiosk::app
