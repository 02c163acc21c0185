#include "arkiosk/app/cli.hpp"

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>
#include <unistd.h>

#include "arkiosk/app/run_command.hpp"
#include "arkiosk/app/calibration_commands.hpp"
#include "arkiosk/app/camera_commands.hpp"
#include "arkiosk/app/demo_command.hpp"
#include "arkiosk/app/drop_command.hpp"
#include "arkiosk/app/field_command.hpp"
#include "arkiosk/app/render_commands.hpp"
#include "arkiosk/app/self_check.hpp"
#include "arkiosk/runtime/runtime.hpp"
#include "arkiosk/app/tracker_commands.hpp"
#include "arkiosk/camera/shared_frames.hpp"
#include "arkiosk/core/event_log.hpp"
#include "arkiosk/core/log.hpp"
#include "arkiosk/core/test_hooks.hpp"

namespace arkiosk::app {
namespace {

constexpr int kOk = 0;
constexpr int kFailed = 1;
constexpr int kUsage = 2;

struct Options {
  std::string config_path;
  std::string log_level;
  std::string events_path;
};

// Loads the configuration: --config if given (it must exist), else the box's default
// file if present, else the built-in defaults.
int load_configuration(const Options& options, Settings& settings) {
  ConfigSchema schema;
  bind_settings(schema, settings);
  std::string source = options.config_path;
  std::error_code ec;
  if (source.empty() && std::filesystem::exists(kDefaultConfigPath, ec)) {
    source = kDefaultConfigPath;
  }
  if (!source.empty()) {
    if (auto loaded = schema.load_file(source); !loaded) {
      std::cerr << "arkiosk: configuration rejected:\n" << loaded.error().message << "\n";
      return kUsage;
    }
  }
  if (auto valid = validate_settings(settings, source.empty() ? "defaults" : source); !valid) {
    std::cerr << "arkiosk: configuration rejected:\n" << valid.error().message << "\n";
    return kUsage;
  }
  if (!options.log_level.empty()) settings.log_level = options.log_level;
  if (auto ok = set_log_level(settings.log_level); !ok) {
    std::cerr << "arkiosk: " << ok.error().message << "\n";
    return kUsage;
  }
  return kOk;
}

// A step size from the self-check's JSON: null where the range does not hold that depth.
std::string millimetres(const nlohmann::json& value) {
  return value.is_number() ? fmt::format("{:.3g} mm", value.get<double>()) : "n/a";
}

struct SelfCheckRequest {
  std::string scene = "table";  // Fig. 5.1: two virtual chairs behind the real table
  std::string frames_out;       // a PNG pattern for the composited frames; empty: none
  int frames = 90;
};

// The core checks' figures, one log line each.
void log_checks(const nlohmann::json& checks) {
  auto log = logger("app");
  log->info("Eq. 1 vs GL projection: max {:.2e} px over {} points, row down: {}",
            checks["projection"]["max_error_px"].get<double>(), checks["projection"]["points"].get<int>(),
            checks["projection"]["row_down"].get<bool>());
  log->info("depth buffer <-> camera Z: max relative error {:.2e}; one {}-bit step is {} "
            "at 1 m and {} mid-range",
            checks["depth"]["max_relative_error"].get<double>(), checks["depth"]["depth_bits"].get<int>(),
            millimetres(checks["depth"]["step_mm_at_1m"]), millimetres(checks["depth"]["step_mm_at_mid"]));
  log->info("state store round trip: {}", checks["state_store"]["ok"].get<bool>() ? "ok" : "FAILED");
  const auto& tracker = checks["tracker"];
  if (tracker.contains("skipped")) {
    log->info("tracker: {}", tracker["skipped"].get<std::string>());
  } else {
    log->info("tracker {}: {} reports in {} s ({:.1f} Hz), {} lost, {} rejected", tracker.value("serial", "?"),
              tracker["reports"].get<std::uint64_t>(), tracker["seconds"].get<double>(),
              tracker["rate_hz"].get<double>(), tracker["lost"].get<std::uint64_t>(),
              tracker["rejected"].get<std::uint64_t>());
  }
}

// The camera half: the emulated camera's frames (served by arkiosk-emulate --camera) with
// the scene's virtual objects, occluded by its registered real models. False when it failed.
bool composite_over_camera(const Settings& settings, const SelfCheckRequest& demo, nlohmann::json& report) {
  auto log = logger("app");
  if constexpr (!kTestHooks) {
    log->info("no emulated camera in a box build: skipping the composite");
    return true;
  }
  if (std::getenv(camera::kEmulatedCameraEnv) == nullptr) {
    log->info("no emulated camera ({} is not set; scripts/demo runs arkiosk-emulate --camera {}): skipping the "
              "composite",
              camera::kEmulatedCameraEnv, demo.scene);
    return true;
  }
  auto shown = show_over_camera(demo.scene, "emulated", demo.frames, demo.frames_out, settings);
  if (!shown) {
    log->error("composite over the emulated camera failed: {}", shown.error().message);
    return false;
  }
  report["composite"] = *shown;
  log->info("{} frames of the {} scene over the emulated camera: render + present median {:.1f} ms{}",
            (*shown)["frames"].get<std::uint64_t>(), demo.scene, (*shown)["frame_ms_median"].get<double>(),
            demo.frames_out.empty() ? std::string() : ", written to " + demo.frames_out);
  return true;
}

int command_self_check(const Settings& settings, const SelfCheckRequest& demo) {
  auto log = logger("app");
  log->info("running the core self-check and streaming the tracker; then the {} scene over the emulated "
            "camera, and its virtual objects dropped under gravity",
            demo.scene);
  char scratch_template[] = "/tmp/arkiosk-demo-XXXXXX";
  const char* scratch = ::mkdtemp(scratch_template);
  if (scratch == nullptr) {
    log->error("cannot create a scratch directory under /tmp");
    return kFailed;
  }
  auto report = run_self_check(settings, scratch);
  std::error_code ec;
  std::filesystem::remove_all(scratch, ec);
  if (!report) {
    log->error("self-check could not run: {}", report.error().message);
    return kFailed;
  }
  log_checks(report->at("checks"));
  bool ok = report->at("ok").get<bool>();
  (ok ? log->info("self-check passed") : log->error("self-check FAILED"));
  if (!composite_over_camera(settings, demo, *report)) ok = false;
  // Gravity (paper, 6.2): each virtual object let go where the scene puts it, on the
  // registered models' depth map, as `arkiosk drop` does, with the scene's own down (its
  // camera looks down at the table, so the screen's down would be a slope).
  if (auto dropped = drop_all(demo.scene, settings, Vec3(0, 0, -1)); dropped) {
    (*report)["gravity"] = *dropped;
  } else {
    log->error("gravity: {}", dropped.error().message);
    ok = false;
  }
  if (!ok) (*report)["ok"] = false;
  std::cout << report->dump(2) << "\n";
  return ok ? kOk : kFailed;
}

void add_self_check_command(CLI::App& app, const std::function<void(CLI::App*, Action)>& set_action) {
  auto demo = std::make_shared<SelfCheckRequest>();
  auto* demo_cmd = app.add_subcommand("self-check", "check the maths, the state store and the tracker, then composite "
                                                    "and drop a scene over the emulated camera");
  demo_cmd->add_option("--scene", demo->scene, "the scene composited over the emulated camera")
      ->capture_default_str();
  demo_cmd->add_option("--frames", demo->frames, "how many frames to composite")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  demo_cmd->add_option("--frames-out", demo->frames_out, "write the composited frames as PNGs (a pattern with %d)");
  set_action(demo_cmd, [demo](const Settings& s) { return command_self_check(s, *demo); });
}

void add_config_commands(CLI::App& app, const std::function<void(CLI::App*, Action)>& set_action) {
  auto* config = app.add_subcommand("config", "the configuration");
  config->require_subcommand(1);
  set_action(config->add_subcommand("check", "validate the configuration and exit"),
             [](const Settings&) {
               logger("app")->info("configuration is valid");
               return kOk;
             });
  set_action(config->add_subcommand("show", "print every key with its effective value"),
             [](const Settings& s) {
               Settings copy = s;
               ConfigSchema schema;
               bind_settings(schema, copy);
               std::cout << schema.describe();
               return kOk;
             });
}

// Every verb, each with its options and its action (given to `set_action`).
void add_verbs(CLI::App& app, const std::function<void(CLI::App*, Action)>& set_action) {
  add_self_check_command(app, set_action);
  add_run_command(app, set_action);
  if constexpr (kTestHooks) add_demo_command(app, set_action);  // it drives the emulators: not on the box

  auto* calibrate = app.add_subcommand("calibrate", "calibrate the camera and the pointer");
  calibrate->require_subcommand(1);
  auto* register_ = app.add_subcommand("register", "register the tracker and real objects to the world");
  register_->require_subcommand(1);
  add_calibration_commands(*calibrate, *register_, set_action);
  add_field_command(*calibrate, set_action);

  auto* tracker = app.add_subcommand("tracker", "the 6D tracker: list, info, stream, record");
  tracker->require_subcommand(1);
  add_tracker_commands(*tracker, set_action);

  auto* camera = app.add_subcommand("camera", "the camera: list, grab a frame");
  camera->require_subcommand(1);
  add_camera_commands(*camera, set_action);

  auto* render = app.add_subcommand("render", "render a scene headless: a frame or a depth map");
  render->require_subcommand(1);
  add_render_commands(*render, set_action);

  add_drop_command(app, set_action);

  add_config_commands(app, set_action);
}

}  // namespace

int run_cli(int argc, char** argv) {
  CLI::App app{"arkiosk: augmented-reality kiosk appliance (occlusion, collision and gravity "
               "between real and virtual objects)",
               "arkiosk"};
  app.set_version_flag("--version", "arkiosk " ARKIOSK_VERSION);
  app.require_subcommand(0, 1);  // none: validate the configuration, then show help
  app.fallthrough();

  Options options;
  app.add_option("--config", options.config_path, "configuration file (TOML)")
      ->check(CLI::ExistingFile);
  app.add_option("--log-level", options.log_level, "trace, debug, info, warn, error, critical, off");
  app.add_option("--events", options.events_path,
                 "write what happens as JSON lines to this file, for programs to read (docs/events.md)");

  // The action to run once the configuration is loaded.
  std::function<int(const Settings&)> action;
  const std::function<void(CLI::App*, Action)> set_action = [&](CLI::App* cmd, Action fn) {
    cmd->callback([&action, fn] { action = fn; });
  };

  add_verbs(app, set_action);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kOk : kUsage;
  }

  Settings settings;
  if (const int rc = load_configuration(options, settings); rc != kOk) return rc;
  if (!action) {
    std::cerr << app.help();
    return kUsage;
  }
  if (!options.events_path.empty()) {
    if (auto opened = open_events(options.events_path); !opened) {
      std::cerr << "arkiosk: " << opened.error().message << "\n";
      return kFailed;
    }
  }
  const int rc = action(settings);
  emit_event("exit", {{"code", rc}});
  close_events();
  return rc;
}

}  // namespace arkiosk::app
