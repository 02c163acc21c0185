#pragma once
// Test only: emulated devices loaded into the arkiosk process itself, for end-to-end runs
// of the real binary (hil/). The GPIO chip's event requests hand out fds that umockdev
// cannot pass between processes, so its emulator must live in the process that reads
// the buttons; the tracker's emulator then shares that process's umockdev testbed (one
// per process). Never loaded by default: only `calibrate field --test-emulate-buttons`.
//
// The process must run under umockdev's preload (umockdev-wrapper). The code lives in
// hil/tools/test_emulation.cpp and is linked into `arkiosk` only when the build has
// umockdev (ARKIOSK_TEST_EMULATION); elsewhere start_test_emulation() fails saying so.
#include <filesystem>
#include <memory>

#include <CLI/CLI.hpp>

#include "arkiosk/core/error.hpp"

namespace arkiosk::app {

struct TestEmulation {
  // {"presses": [{"button": "ok", "at_s": 1.0, "hold_ms": 80, "bounce_ms": 5}, ...]}: the
  // four buttons on an emulated gpiochip0 (lines BTN_UP, BTN_DOWN, BTN_OK, BTN_BACK, the
  // [buttons] defaults), pressed at these times after the process has requested all
  // four lines (when its button driver opened). bounce_ms up to 50, below hold_ms;
  // presses of one button may not overlap; unknown keys are refused. With
  // "clock": "emulator" the times count from the emulated devices' t = 0 instead
  // (arkiosk-emulate's start, its trajectory's and its camera's; or this process's
  // tracker's), so a press lands in the pose or view it is meant for however long the
  // process took to start; a press that was due before the buttons opened is an error,
  // and then none is played.
  std::filesystem::path buttons_script;
  // Optional: a tracker trajectory (hil/trajectories, the arkiosk-trajectory format)
  // played by an emulated tracker in this process.
  std::filesystem::path tracker_trajectory;
};

// A verb's test-only options for it: --test-emulate-buttons SCRIPT and
// --test-emulate-tracker TRAJECTORY (which needs the first), in the help's "Test only" group.
void add_test_emulation_options(CLI::App& command, TestEmulation& emulation);
// What the options asked for: nothing (null) without a button script.
Result<std::shared_ptr<void>> start_test_emulation_if_asked(const TestEmulation& emulation);

// Starts the emulators; they run until the handle is dropped (after the drivers that
// use them are closed). Fails naming the file or the device that did not come up.
Result<std::shared_ptr<void>> start_test_emulation(const TestEmulation& emulation);

}  // namespace arkiosk::app
