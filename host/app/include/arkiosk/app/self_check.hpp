#pragma once
// What `arkiosk demo` runs until the emulated kiosk exists: it proves on this machine
// that the camera model, the GL projection, the depth conversions and the state store
// agree with each other, and streams the tracker when one is attached (under
// scripts/demo, the emulated one).
#include <filesystem>

#include <nlohmann/json.hpp>

#include "arkiosk/runtime/runtime.hpp"
#include "arkiosk/core/error.hpp"

namespace arkiosk::app {

// Runs every check; the result holds the measured figures and "ok" per check.
// The state store is exercised in scratch_dir, never in the real state directory.
Result<nlohmann::json> run_self_check(const runtime::Settings& settings,
                                      const std::filesystem::path& scratch_dir);

}  // namespace arkiosk::app
