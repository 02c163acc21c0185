#pragma once
// What the calibration and registration verbs share (calibration_commands.cpp,
// registration_commands.cpp): the output options, and a result saved into the state
// store only when it passed its quality gate. Private to host/app.
#include <functional>
#include <string>
#include <string_view>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "arkiosk/app/calibration_commands.hpp"
#include "arkiosk/core/log.hpp"
#include "arkiosk/core/state_store.hpp"

namespace arkiosk::app::calib_verbs {

inline constexpr int kOk = 0;
inline constexpr int kFailed = 1;

// What every verb shares: the output and where results are saved.
struct Output {
  bool json = false;
  bool save = false;
  std::string state_dir;  // overrides the configuration's state_dir
};

inline auto log() { return logger("calib"); }
// Logs the error; kFailed.
int failed(const Error& e);
// The JSON on stdout, with --json.
void print(const Output& out, const nlohmann::json& j);
Result<StateStore> open_store(const Output& out, const Settings& settings);
// Saves `doc` as `name` when asked and the result passed; says what it did; prints `j`.
int finish(const Output& out, const Settings& settings, bool passed, std::string_view name, const StateDocument& doc,
           nlohmann::json& j);
// --json, --save, --state-dir.
void add_output_options(CLI::App* cmd, Output& out);

// `register points|image|tracker`.
void add_registration_commands(CLI::App& register_, const std::function<void(CLI::App*, Action)>& set_action);

}  // namespace arkiosk::app::calib_verbs
