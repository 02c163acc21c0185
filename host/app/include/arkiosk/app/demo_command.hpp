#pragma once
// `arkiosk demo [--scene table|doorway|wall|all] [--headless] [--out DIR]`: the appliance
// (`arkiosk run`) on emulated devices, playing the paper's story one scene at a time:
//
//   table    Fig. 5.1 the two virtual chairs behind the real table (model-based occlusion),
//            Fig. 4.1 the registered table's wireframe over the video, then the menu, on the
//            emulated buttons, drops the block, the ball and the bottle: Fig. 6.2 at rest
//   doorway  Fig. 5.2 the virtual sofa through the real doorway (depth-based occlusion)
//   wall     Fig. 6.1 the pointer carries the virtual lamp into the real wall, which stops it
//
// Each scene is one run of this same binary: `arkiosk-emulate --camera SCENE` serves the
// emulated camera over shared memory, and the run loads the emulated GPIO chip and tracker
// into itself (the GPIO chip's event fds cannot cross processes: docs/hil.md) with the
// scene's button script and trajectory. The figures are the run's snapshots, taken when
// their moment comes (SnapshotSpec, runtime/runtime.hpp). It opens a window when a display exists;
// headless (or with --headless) it writes DIR/fig-*.png and DIR/SCENE.mp4 and prints
// where they are, as JSON on stdout.
//
// The demo's state is its own (a scratch folder), seeded with the emulated pointer's
// calibration, so that the lamp can be carried without calibrating first.
#include <functional>

#include <CLI/CLI.hpp>

#include "arkiosk/app/calibration_commands.hpp"  // Action

namespace arkiosk::app {

void add_demo_command(CLI::App& app, const std::function<void(CLI::App*, Action)>& set_action);

}  // namespace arkiosk::app
