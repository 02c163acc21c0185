#include "arkiosk/app/run_command.hpp"

#include <memory>

#include "arkiosk/app/render_commands.hpp"  // add_display_options
#include "arkiosk/app/test_emulation.hpp"
#include "arkiosk/core/log.hpp"
#include "arkiosk/core/test_hooks.hpp"
#include "arkiosk/runtime/runtime.hpp"

namespace arkiosk::app {
namespace {

struct RunOptions {
  runtime::ApplianceRequest request;
  TestEmulation emulation;  // test only
};

}  // namespace

int run_appliance_emulated(runtime::ApplianceRequest request, const TestEmulation& emulation, const Settings& s,
                           const char* module) {
  auto started = start_test_emulation_if_asked(emulation);
  if (!started) {
    logger(module)->error("{}", started.error().message);
    return 1;
  }
  request.emulation = std::move(*started);
  return runtime::run_appliance(std::move(request), s);
}

void add_run_command(CLI::App& app, const std::function<void(CLI::App*, Action)>& set_action) {
  auto o = std::make_shared<RunOptions>();
  runtime::ApplianceRequest& r = o->request;
  auto* c = app.add_subcommand("run", "run the kiosk on the configured devices (the appliance)");
  c->add_option("--camera", r.camera, "the camera source: libcamera[:ID], file:PATH, shm:NAME or emulated "
                                      "(default: camera.source)");
  c->add_option("--max-s", r.max_s, "stop after this many seconds (0: on SIGTERM or SIGINT)")->check(CLI::Range(0.0, 1e7));
  add_display_options(*c, r.display);
  c->add_option("--snapshot", r.snapshots,
                "keep a frame as SNAPSHOT_DIR/NAME.png: NAME=SECONDS (after the first camera frame), NAME=rest[+S] "
                "(after a drop came to rest), NAME=blocked[+S] (after the pointer's object was stopped), "
                "NAME=verdict[+S] (after a field calibration's verdict was shown); ',wireframe' draws the real "
                "models' wireframe in it. Repeatable");
  c->add_option("--snapshot-dir", r.snapshot_dir, "where the snapshots go")->capture_default_str();
  c->add_flag("--exit-after-snapshots", r.exit_after_snapshots, "stop once every snapshot is taken");
  if constexpr (kTestHooks) {
    c->add_option("--test-stall-realtime-at", r.stall_realtime_at_s,
                  "TEST ONLY: make the real-time loop hang this many seconds after the start (the service "
                  "watchdog's test)")
        ->check(CLI::Range(0.0, 1e7))
        ->group("Test only");
  }
  add_test_emulation_options(*c, o->emulation);
  set_action(c, [o](const Settings& s) { return run_appliance_emulated(o->request, o->emulation, s, "run"); });
}

}  // namespace arkiosk::app
