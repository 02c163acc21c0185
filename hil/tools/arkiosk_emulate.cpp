// arkiosk-emulate: serves an emulated tracker to another program, the way the real
// arkiosk meets it in HIL scenarios and the demo:
//
//   arkiosk-emulate [options] -- arkiosk tracker stream --seconds 5
//
// The emulator runs here without umockdev's preload; the command runs with it
// (LD_PRELOAD, UMOCKDEV_DIR), so its real hidapi finds the emulated device.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <functional>
#include <optional>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>
#include <vector>

#include <CLI/CLI.hpp>

#include "arkiosk/camera/shared_frames.hpp"
#include "arkiosk/hil/motions.hpp"
#include "arkiosk/hil/tracker_emulator.hpp"
#include "arkiosk/hil/trajectory.hpp"
#include "arkiosk/core/event_log.hpp"
#include "arkiosk/core/time.hpp"
#include "arkiosk/hil_camera/camera_server.hpp"
#include "arkiosk/hil_camera/target_views.hpp"
#include "arkiosk/render/scene.hpp"

namespace {

// A line to stderr in one write(2). The program under test writes to the same stderr,
// and std::cerr, unbuffered, writes each << piece apart: a log line of the program's
// could land in the middle of ours (a test once read "arkiosk-emulate: unplugged
// [time] [tracker] [warning] ..." as one line). Say{} << ... << "\n"; is written whole.
class Say {
 public:
  Say() = default;
  Say(const Say&) = delete;
  Say& operator=(const Say&) = delete;
  ~Say() {
    const std::string line = text_.str();
    [[maybe_unused]] const ssize_t written = ::write(STDERR_FILENO, line.data(), line.size());
  }
  template <typename T>
  Say& operator<<(const T& value) {
    text_ << value;
    return *this;
  }

 private:
  std::ostringstream text_;
};
// A stop asked of the emulator is passed on to the command (the appliance under test
// must see the service manager's SIGTERM itself), once.
std::atomic<int> stop_signal{0};
extern "C" void on_stop_signal(int sig) { stop_signal = sig; }
std::atomic<bool> faults_go{false};
extern "C" void on_faults_signal(int) { faults_go = true; }

// The target camera with its board moved by the script: each frame shows the view due
// at its time, counted from the trajectory's origin (the tracker's clock).
class ScriptedTarget final : public arkiosk::camera::FrameSource {
 public:
  ScriptedTarget(std::unique_ptr<arkiosk::hil::TargetCamera> camera, arkiosk::hil::TargetViews views,
                 arkiosk::TimeNs origin_ns)
      : camera_(std::move(camera)), views_(std::move(views)), origin_ns_(origin_ns) {}
  arkiosk::Result<arkiosk::camera::CapturedFrame> next(arkiosk::TimeNs timeout_ns) override {
    camera_->set_pose(views_.at(arkiosk::ns_to_s(arkiosk::monotonic_ns() - origin_ns_)));
    return camera_->next(timeout_ns);
  }
  arkiosk::ImageSize size() const override { return camera_->size(); }
  std::string describe() const override { return camera_->describe() + ", scripted"; }
  arkiosk::camera::SourceStatus status() const override { return camera_->status(); }

 private:
  std::unique_ptr<arkiosk::hil::TargetCamera> camera_;
  arkiosk::hil::TargetViews views_;
  arkiosk::TimeNs origin_ns_;
};
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Serve an emulated arkiosk tracker (USB HID through umockdev) to COMMAND",
               "arkiosk-emulate"};
  arkiosk::hil::EmulatorOptions options;
  options.in_process = false;
  double unplug_at = -1, replug_at = -1, plug_at = -1;
  std::string trajectory_file, camera_scene, target_views_file;
  double camera_rate = 30.0;
  std::vector<std::string> command;
  app.add_option("--serial", options.serial, "the tracker's serial number");
  app.add_option("--rate", options.rate_hz, "initial report rate, Hz")->check(CLI::Range(1, 1000));
  app.add_option("--protocol-version", options.protocol_version,
                 "protocol version the tracker claims (to test the handshake)");
  app.add_option("--drift-ppm", options.drift_ppm, "device clock error, ppm");
  app.add_option("--queue", options.queue_reports,
                 "reports the emulated kernel queue holds (the kernel's: 64)")
      ->check(CLI::Range(1, 100000));
  app.add_option("--trajectory", trajectory_file,
                 "scripted motion (hil/trajectories/*.json); default: the pivot demo")
      ->check(CLI::ExistingFile);
  app.add_option("--camera", camera_scene,
                 "also serve an emulated camera that renders this scene (a file, or table, doorway, "
                 "wall); COMMAND opens it as --source emulated");
  app.add_option("--target-camera", target_views_file,
                 "serve instead the camera-calibration target camera: a pinhole of known intrinsics over a "
                 "chessboard moved by this script (hil/camera/.../target_views.hpp)")
      ->check(CLI::ExistingFile)
      ->excludes("--camera");
  app.add_option("--camera-rate", camera_rate, "the emulated camera's frame rate, Hz")->check(CLI::Range(1.0, 240.0));
  // Timed from the first report the client reads, not from our start: a client that is
  // slow to start (a sanitizer build, a loaded machine) must still see the unplug.
  app.add_option("--unplug-at", unplug_at,
                 "unplug the tracker this many seconds after the client's first report");
  app.add_option("--replug-at", replug_at,
                 "plug it back in this many seconds after the client's first report");
  // Timed from the command's start: the tracker is not there when the command starts.
  app.add_option("--plug-at", plug_at,
                 "start with the tracker unplugged and plug it in this many seconds after COMMAND starts")
      ->check(CLI::Range(0.0, 3600.0));
  // Faults for the fault tests (tests/faults), timed from the client's first report too.
  int plug_cycles = 0;
  double cycle_s = 1.0, corrupt_percent = 0, stall_s = 2.0;
  std::vector<double> stall_at;
  app.add_option("--plug-cycles", plug_cycles,
                 "unplug and replug the tracker this many times, one cycle every --cycle-s (unplugged for "
                 "the first half), from --cycle-s after the client's first report")
      ->check(CLI::Range(0, 100000));
  app.add_option("--cycle-s", cycle_s, "the period of --plug-cycles, s")->check(CLI::Range(0.05, 3600.0));
  app.add_option("--corrupt-percent", corrupt_percent,
                 "corrupt this share of the reports delivered (one bit flipped: its check fails)")
      ->check(CLI::Range(0.0, 100.0));
  app.add_option("--camera-stall-at", stall_at,
                 "stall the emulated camera (no frame) this many seconds after the client's first report; "
                 "may be given again")
      ->check(CLI::Range(0.0, 3600.0));
  app.add_option("--camera-stall-s", stall_s, "how long each camera stall lasts, s")->check(CLI::Range(0.01, 600.0));
  bool faults_on_usr1 = false;
  app.add_flag("--faults-on-usr1", faults_on_usr1,
               "time the faults (--unplug-at, --replug-at, --plug-cycles, --corrupt-percent, --camera-stall-at) "
               "from a SIGUSR1, which a test sends once COMMAND is up, not from the client's first report: a "
               "client that reads its tracker while it sets up would otherwise meet faults it has no screen for yet");
  std::string events_path;
  app.add_option("--events", events_path,
                 "write each fault as it is made, and the counters at the end, as JSON lines (docs/events.md)");
  app.add_option("command", command, "the program to run against the tracker")->required();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }

  // What the receivers do: the trajectory asked for, else the camera scene's rig
  // trajectory, else the pivot demo. The camera, if any, rides on the same camera receiver.
  std::optional<arkiosk::render::Scene> scene;
  if (!camera_scene.empty()) {
    auto loaded = arkiosk::render::load_named_scene(camera_scene, ARKIOSK_SOURCE_SCENES);
    if (!loaded) {
      Say{} << "arkiosk-emulate: --camera: " << loaded.error().message << "\n";
      return 2;
    }
    scene = std::move(*loaded);
    if (trajectory_file.empty() && scene->rig) trajectory_file = scene->rig->trajectory.string();
  }
  std::function<arkiosk::hil::ReceiverPoses(double)> poses = arkiosk::hil::pivot_demo;
  if (!trajectory_file.empty()) {
    auto trajectory = arkiosk::hil::load_trajectory(trajectory_file);
    if (!trajectory) {
      Say{} << "arkiosk-emulate: " << trajectory.error().message << "\n";
      return 2;
    }
    poses = [t = *trajectory](double s) { return t.at(s); };
  }
  auto emulator = arkiosk::hil::TrackerEmulator::start(arkiosk::hil::motion_from(poses), options);
  if (!emulator) {
    Say{} << "arkiosk-emulate: " << emulator.error().message << "\n";
    return 1;
  }
  std::unique_ptr<arkiosk::hil::CameraServer> camera;
  if (scene) {
    arkiosk::hil::RigPath path;  // none: the camera stays at the scene's pose
    if (scene->rig) {
      // The receivers' true poses at a host time: their poses at that device time.
      const arkiosk::hil::TrackerEmulator* tracker = emulator->get();
      // `camera` is declared after `emulator`, so its thread stops before the tracker goes.
      const double drift = 1.0 + 1e-6 * options.drift_ppm;  // the device clock runs this much fast
      path = [poses, tracker, drift](arkiosk::TimeNs t_ns) -> std::optional<arkiosk::hil::RigPoses> {
        const double device_s = drift * arkiosk::ns_to_s(t_ns - tracker->clock_origin_ns());
        const arkiosk::hil::ReceiverPoses at = poses(device_s);
        return arkiosk::hil::RigPoses{at.camera, at.object};
      };
    }
    const std::string shm_name = arkiosk::camera::default_shared_camera_name();
    auto served = arkiosk::hil::CameraServer::start(*scene, std::move(path), {shm_name, camera_rate});
    if (!served) {
      Say{} << "arkiosk-emulate: " << served.error().message << "\n";
      return 1;
    }
    camera = std::move(*served);
    ::setenv(arkiosk::camera::kEmulatedCameraEnv, shm_name.c_str(), 1);
    Say{} << "arkiosk-emulate: camera " << scene->size.width << "x" << scene->size.height << " at "
              << camera_rate << " Hz on " << shm_name
              << (scene->rig ? ", riding on the camera receiver" : ", standing still") << "\n";
  }
  if (!target_views_file.empty()) {
    auto views = arkiosk::hil::load_target_views(target_views_file);
    if (!views) {
      Say{} << "arkiosk-emulate: --target-camera: " << views.error().message << "\n";
      return 2;
    }
    arkiosk::hil::TargetCameraOptions target_options = views->camera;
    target_options.rate_hz = camera_rate;
    const arkiosk::TimeNs origin = (*emulator)->clock_origin_ns();
    const std::string shm_name = arkiosk::camera::default_shared_camera_name();
    auto served = arkiosk::hil::CameraServer::serve(
        [target_options, views = *views, origin]() -> arkiosk::Result<std::unique_ptr<arkiosk::camera::FrameSource>> {
          auto target = arkiosk::hil::TargetCamera::create(target_options);
          if (!target) return tl::unexpected(target.error());
          return std::make_unique<ScriptedTarget>(std::move(*target), views, origin);
        },
        {shm_name, camera_rate});
    if (!served) {
      Say{} << "arkiosk-emulate: " << served.error().message << "\n";
      return 1;
    }
    camera = std::move(*served);
    ::setenv(arkiosk::camera::kEmulatedCameraEnv, shm_name.c_str(), 1);
    Say{} << "arkiosk-emulate: target camera " << target_options.size.width << "x" << target_options.size.height
              << " at " << camera_rate << " Hz on " << shm_name << ", " << views->views.size() << " scripted views\n";
  }
  if (!events_path.empty()) {
    if (auto opened = arkiosk::open_events(events_path); !opened) {
      Say{} << "arkiosk-emulate: " << opened.error().message << "\n";
      return 1;
    }
  }
  const std::string root = (*emulator)->root_dir();
  arkiosk::emit_event("started", {{"command", "arkiosk-emulate"}, {"serial", options.serial}, {"plugged", plug_at < 0},
                                  {"trajectory_origin_ns", (*emulator)->clock_origin_ns()}, {"camera", camera != nullptr}});
  if (plug_at >= 0) {
    (*emulator)->unplug();
    Say{} << "arkiosk-emulate: tracker " << options.serial << " unplugged; plugging it in " << plug_at
              << " s after the command starts (testbed " << root << ")\n";
  } else {
    Say{} << "arkiosk-emulate: tracker " << options.serial << " at /dev/hidraw0 (testbed " << root << ")\n";
  }
  // The trajectory's t = 0 on the host's clock: the camera's and the tracker's.
  ::setenv(arkiosk::hil::kTrajectoryOriginEnv, std::to_string((*emulator)->clock_origin_ns()).c_str(), 1);
  Say{} << "arkiosk-emulate: trajectory origin " << (*emulator)->clock_origin_ns() << " ns (CLOCK_MONOTONIC)\n";
  std::signal(SIGTERM, on_stop_signal);
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGUSR1, on_faults_signal);

  const pid_t child = ::fork();
  if (child < 0) {
    std::perror("arkiosk-emulate: fork");
    return 1;
  }
  if (child == 0) {
    const char* old = std::getenv("LD_PRELOAD");
    const std::string preload =
        std::string("libumockdev-preload.so.0") + (old != nullptr ? std::string(":") + old : "");
    ::setenv("LD_PRELOAD", preload.c_str(), 1);
    ::setenv("UMOCKDEV_DIR", root.c_str(), 1);
    std::vector<char*> args;
    for (auto& a : command) args.push_back(a.data());
    args.push_back(nullptr);
    ::execvp(args[0], args.data());
    std::perror(("arkiosk-emulate: cannot run " + command[0]).c_str());
    ::_exit(127);
  }

  const auto started = std::chrono::steady_clock::now();
  std::optional<std::chrono::steady_clock::time_point> first_report;
  bool unplugged = false, replugged = false, plugged = plug_at < 0, forwarded = false;
  int cycles_done = 0;
  bool cycling_out = false;  // within a cycle's unplugged half
  std::size_t stalls_done = 0;
  std::sort(stall_at.begin(), stall_at.end());
  std::uint64_t corrupted_asked = 0, delivered_before = 0;  // reports before the faults' clock started
  int status = 0;
  while (::waitpid(child, &status, WNOHANG) == 0) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
    const auto now = std::chrono::steady_clock::now();
    if (const int sig = stop_signal.load(); sig != 0 && !forwarded) {
      ::kill(child, sig);
      forwarded = true;
    }
    if (!plugged && std::chrono::duration<double>(now - started).count() >= plug_at) {
      (*emulator)->replug();
      plugged = true;
      Say{} << "arkiosk-emulate: plugged in " << plug_at << " s after the command started\n";
      arkiosk::emit_event("tracker_plugged", {{"why", "--plug-at"}, {"after_start_s", plug_at}});
    }
    if (!first_report) {
      if ((*emulator)->counters().delivered == 0 || (faults_on_usr1 && !faults_go)) continue;
      first_report = now;
      delivered_before = (*emulator)->counters().delivered;
      if (faults_on_usr1) arkiosk::emit_event("faults_started", {{"after_start_s", std::chrono::duration<double>(now - started).count()}});
    }
    const double t = std::chrono::duration<double>(now - *first_report).count();
    if (unplug_at >= 0 && !unplugged && t >= unplug_at) {
      (*emulator)->unplug();
      unplugged = true;
      Say{} << "arkiosk-emulate: unplugged " << t << " s after the first report\n";
      arkiosk::emit_event("tracker_unplugged", {{"why", "--unplug-at"}, {"after_first_report_s", t}});
    }
    if (replug_at >= 0 && unplugged && !replugged && t >= replug_at) {
      (*emulator)->replug();
      replugged = true;
      Say{} << "arkiosk-emulate: replugged " << t << " s after the first report\n";
      arkiosk::emit_event("tracker_plugged", {{"why", "--replug-at"}, {"after_first_report_s", t}});
    }
    if (cycles_done < plug_cycles) {
      const double phase = t / cycle_s - 1.0 - cycles_done;  // [0, 0.5): out, [0.5, 1): in
      if (!cycling_out && phase >= 0.0) {
        (*emulator)->unplug();
        cycling_out = true;
        arkiosk::emit_event("tracker_unplugged", {{"why", "--plug-cycles"}, {"cycle", cycles_done + 1}, {"after_first_report_s", t}});
      } else if (cycling_out && phase >= 0.5) {
        (*emulator)->replug();
        cycling_out = false;
        arkiosk::emit_event("tracker_plugged", {{"why", "--plug-cycles"}, {"cycle", cycles_done + 1}, {"after_first_report_s", t}});
        if (++cycles_done == plug_cycles)
          Say{} << "arkiosk-emulate: " << plug_cycles << " unplug/replug cycles done " << t
                    << " s after the first report\n";
      }
    }
    if (corrupt_percent > 0) {
      // A share of the reports since the faults began, spread over them (not a burst of
      // the setup's share at the start).
      const auto want = static_cast<std::uint64_t>(
          1e-2 * corrupt_percent * static_cast<double>((*emulator)->counters().delivered - delivered_before));
      if (want > corrupted_asked) {
        (*emulator)->corrupt_next(static_cast<unsigned>(want - corrupted_asked));
        corrupted_asked = want;
      }
    }
    if (camera && stalls_done < stall_at.size() && t >= stall_at[stalls_done]) {
      camera->stall_until(arkiosk::monotonic_ns() + static_cast<arkiosk::TimeNs>(stall_s * 1e9));
      Say{} << "arkiosk-emulate: camera stalled for " << stall_s << " s, " << t << " s after the first report\n";
      arkiosk::emit_event("camera_stalled", {{"for_s", stall_s}, {"after_first_report_s", t}, {"stall", stalls_done + 1}});
      ++stalls_done;
    }
  }
  if (corrupt_percent > 0)
    Say{} << "arkiosk-emulate: " << (*emulator)->counters().corrupted << " of " << (*emulator)->counters().delivered
              << " reports corrupted, " << (*emulator)->counters().overflowed << " overflowed\n";
  if (camera && !camera->error().empty()) Say{} << "arkiosk-emulate: camera: " << camera->error() << "\n";
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  const auto counters = (*emulator)->counters();
  arkiosk::emit_event("stopped", {{"command", "arkiosk-emulate"}, {"child_exit_code", code},
                                  {"reports_delivered", counters.delivered}, {"reports_corrupted", counters.corrupted},
                                  {"reports_overflowed", counters.overflowed}, {"plug_cycles_done", cycles_done},
                                  {"camera_stalls", stalls_done},
                                  {"camera_error", camera ? camera->error() : std::string()}});
  arkiosk::close_events();
  return code;
}
