#include "calib_output.hpp"

#include <iostream>

namespace arkiosk::app::calib_verbs {

int failed(const Error& e) {
  log()->error("{}", e.message);
  return kFailed;
}

void print(const Output& out, const nlohmann::json& j) {
  // A file name that is not UTF-8 must not throw: replace what JSON cannot hold.
  if (out.json) std::cout << j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
}

Result<StateStore> open_store(const Output& out, const Settings& settings) {
  return StateStore::open(out.state_dir.empty() ? settings.state_dir : out.state_dir);
}

int finish(const Output& out, const Settings& settings, bool passed, std::string_view name,
           const StateDocument& doc, nlohmann::json& j) {
  j["saved"] = false;
  if (out.save && passed) {
    auto store = open_store(out, settings);
    if (!store) return failed(store.error());
    if (auto ok = store->save(name, doc); !ok) {
      log()->error("not saved: the stored {} calibration is left as it was", name);
      return failed(ok.error());
    }
    j["saved"] = true;
    log()->info("saved to {}", store->path_of(name).string());
  } else if (out.save) {
    log()->error("not saved: the stored {} calibration is left as it was", name);
  }
  print(out, j);
  return passed ? kOk : kFailed;
}

void add_output_options(CLI::App* cmd, Output& out) {
  cmd->add_flag("--json", out.json, "print the result as JSON on stdout");
  cmd->add_flag("--save", out.save, "store the result in the state store if it passes its quality gate");
  cmd->add_option("--state-dir", out.state_dir, "the state store's directory (default: the configuration's state_dir)");
}

}  // namespace arkiosk::app::calib_verbs
