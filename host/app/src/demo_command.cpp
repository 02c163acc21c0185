#include "arkiosk/app/demo_command.hpp"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sys/wait.h>
#include <unistd.h>
#include <fcntl.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "arkiosk/app/enum_option.hpp"
#include "arkiosk/field/field.hpp"
#include "arkiosk/runtime/runtime.hpp"
#include "arkiosk/calib/stored.hpp"
#include "arkiosk/core/event_log.hpp"
#include "arkiosk/core/file.hpp"
#include "arkiosk/core/log.hpp"

namespace arkiosk::app {
namespace {

namespace fs = std::filesystem;

auto log() { return logger("demo"); }

// The emulated pointer's tip in its receiver: make_scenes.py's DEMO_TIP, which the
// demo's trajectories (hil/trajectories/carry-lamp.json) are written for.
const Vec3 kDemoTip(0.0, 0.0, 0.15);

struct Story {
  std::string scene;
  std::string trajectory;                   // in hil/trajectories
  render::Occlusion occlusion = render::Occlusion::model;
  std::vector<std::string> snapshots;       // runtime's SnapshotSpec specs
  std::vector<std::string> figures;         // what each snapshot is, for people
  nlohmann::json presses = nlohmann::json::array();
  bool pointer_calibrated = false;
};

// A press on the emulated buttons, with 5 ms of contact bounce, as a technician's.
nlohmann::json press(const char* button, double at_s) {
  return {{"button", button}, {"at_s", at_s}, {"hold_ms", 80}, {"bounce_ms", 5}};
}

std::vector<Story> stories() {
  Story table;
  table.scene = "table";
  table.trajectory = "pivot-calibration.json";
  table.snapshots = {"fig-5.1=1", "fig-4.1=1.5,wireframe", "fig-6.2=rest+1"};
  table.figures = {"Fig. 5.1: the real table hides the virtual chairs (model-based occlusion)",
                   "Fig. 4.1: the registered table's wireframe on its image",
                   "Fig. 6.2: the block, the ball and the bottle at rest on the table"};
  // The menu: OK opens it, Down to "Drop objects" (its place in the menu model), OK
  // drops, Back closes it.
  table.presses = nlohmann::json::array({press("ok", 3.0)});
  double at_s = 3.5;
  for (int i = 0; i < place_of(field::TopItem::drop); ++i, at_s += 0.5) table.presses.push_back(press("down", at_s));
  table.presses.push_back(press("ok", at_s));
  table.presses.push_back(press("back", at_s + 0.5));
  Story doorway;
  doorway.scene = "doorway";
  doorway.trajectory = "still-doorway.json";
  doorway.occlusion = render::Occlusion::depth;
  doorway.snapshots = {"fig-5.2=1.5"};
  doorway.figures = {"Fig. 5.2: the virtual sofa through the real doorway (depth-based occlusion)"};
  Story wall;
  wall.scene = "wall";
  wall.trajectory = "carry-lamp.json";
  wall.snapshots = {"fig-6.1=blocked+0.5"};
  wall.figures = {"Fig. 6.1: the virtual lamp, carried by the pointer, stopped by the real wall"};
  wall.pointer_calibrated = true;
  return {table, doorway, wall};
}

struct DemoRequest {
  std::string scene = "all";
  bool headless = false;
  std::string out = "arkiosk-demo";
  double max_s = 90;  // per scene
  render::OutputMode output = render::OutputMode::composite;  // render.output: the composite, or a keyed signal
};

// arkiosk-emulate: $ARKIOSK_EMULATE, beside this binary, in its build tree, or on PATH.
std::string find_emulator(const fs::path& self) {
  if (const char* env = std::getenv("ARKIOSK_EMULATE")) return env;
  for (const fs::path& p : {self.parent_path() / "arkiosk-emulate",
                            self.parent_path() / ".." / ".." / "hil" / "tracker" / "arkiosk-emulate"}) {
    std::error_code ec;
    if (fs::exists(p, ec)) return p.lexically_normal().string();
  }
  return "arkiosk-emulate";
}

// Runs argv with stdout to `stdout_file`; its exit status (128 + signal when killed).
int run_child(const std::vector<std::string>& argv, const fs::path& stdout_file) {
  const pid_t child = ::fork();
  if (child < 0) return -1;
  if (child == 0) {
    const int fd = ::open(stdout_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) ::dup2(fd, STDOUT_FILENO);
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    ::execvp(args[0], args.data());
    std::perror(("arkiosk demo: cannot run " + argv[0]).c_str());
    ::_exit(127);
  }
  int status = 0;
  while (::waitpid(child, &status, 0) < 0 && errno == EINTR) {
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

Status seed_pointer(const fs::path& state_dir) {
  auto store = StateStore::open(state_dir);
  if (!store) return tl::unexpected(store.error());
  calib::PivotResult pivot;
  pivot.tip_in_receiver = kDemoTip;
  return store->save(calib::kPointerState, calib::pointer_document(pivot));
}

// Where the demo runs: this program, the figures' folder, a scratch folder and the
// emulator; whether it shows a window.
struct DemoPlaces {
  fs::path self, out, scratch, trajectories;
  std::string emulator;
  bool window = false;
};

Result<DemoPlaces> demo_places(const DemoRequest& r) {
  DemoPlaces p;
  std::error_code ec;
  p.self = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return fail(Errc::io, "cannot find this program (/proc/self/exe): " + ec.message());
  p.out = fs::absolute(r.out);
  fs::create_directories(p.out, ec);
  if (ec) return fail(Errc::io, fmt::format("--out {}: {}", p.out.string(), ec.message()));
  char scratch_template[] = "/tmp/arkiosk-demo-XXXXXX";
  if (::mkdtemp(scratch_template) == nullptr) return fail(Errc::io, "cannot create a scratch folder under /tmp");
  p.scratch = scratch_template;
  p.window = !r.headless && (std::getenv("DISPLAY") != nullptr || std::getenv("WAYLAND_DISPLAY") != nullptr);
  p.emulator = find_emulator(p.self);
  p.trajectories = fs::path(scenes_dir()) / ".." / "trajectories";
  return p;
}

// One story told by `arkiosk run` on the emulated devices; its figures, video and summary.
class StoryTeller {
 public:
  StoryTeller(const DemoRequest& r, const Settings& s, DemoPlaces places) : r_(r), s_(s), p_(std::move(places)) {}
  // Fails only when its files cannot be written (the demo stops); a story that went
  // wrong is said and marked in ok().
  Status tell(const Story& story);
  nlohmann::json result() const {
    return {{"figures", figures_}, {"videos", videos_}, {"runs", runs_}, {"out", p_.out.string()}, {"ok", ok_}};
  }
  bool ok() const { return ok_; }

 private:
  Status write_files(const Story& story, const fs::path& dir, const fs::path& video) const;
  std::vector<std::string> argv_of(const Story& story, const fs::path& dir) const;
  void collect(const Story& story, const nlohmann::json& summary, int rc);

  const DemoRequest& r_;
  const Settings& s_;
  DemoPlaces p_;
  nlohmann::json figures_ = nlohmann::json::object(), videos_ = nlohmann::json::object(),
                 runs_ = nlohmann::json::object();
  bool ok_ = true;
};

Status StoryTeller::write_files(const Story& story, const fs::path& dir, const fs::path& video) const {
  const std::string config = fmt::format(
      "[log]\nlevel = \"{}\"\n[state]\ndir = \"{}\"\n[camera]\nsource = \"{}\"\nwidth = 1280\nheight = 720\n"
      "[render]\nocclusion = \"{}\"\noutput = \"{}\"\n[display]\nbackend = \"{}\"\nvideo = \"{}\"\n"
      "[gravity]\nframe = \"world\"\nx = 0.0\ny = 0.0\nz = -1.0\n[world]\nscene = \"{}\"\nobject = \"\"\n"
      "[appliance]\nstatus_interval_s = 5.0\n",
      s_.log_level, (dir / "state").string(), name_of(CameraSource::emulated), name_of(story.occlusion),
      name_of(r_.output), name_of(p_.window ? DisplayBackend::window : DisplayBackend::headless),
      p_.window ? std::string() : video.string(), story.scene);
  if (auto w = write_file_atomically(dir / "arkiosk.toml", config); !w) return w;
  return write_file_atomically(dir / "presses.json", nlohmann::json{{"presses", story.presses}}.dump(1));
}

// The camera rides on the same trajectory as the tracker in the run, so the two agree.
std::vector<std::string> StoryTeller::argv_of(const Story& story, const fs::path& dir) const {
  const std::string trajectory = (p_.trajectories / story.trajectory).lexically_normal().string();
  std::vector<std::string> argv = {p_.emulator, "--camera", story.scene, "--trajectory", trajectory, "--",
                                   "umockdev-wrapper", p_.self.string()};
  if (events_open()) argv.insert(argv.end(), {"--events", (dir / "events.jsonl").string()});
  argv.insert(argv.end(), {"--config", (dir / "arkiosk.toml").string(), "run", "--snapshot-dir", p_.out.string(),
                           "--exit-after-snapshots", "--max-s", fmt::format("{}", r_.max_s),
                           "--test-emulate-buttons", (dir / "presses.json").string(), "--test-emulate-tracker",
                           trajectory});
  for (const auto& spec : story.snapshots) argv.insert(argv.end(), {"--snapshot", spec});
  return argv;
}

void StoryTeller::collect(const Story& story, const nlohmann::json& summary, int rc) {
  for (std::size_t i = 0; i < story.snapshots.size(); ++i) {
    const std::string name = story.snapshots[i].substr(0, story.snapshots[i].find('='));
    if (summary.is_object() && summary.contains("snapshots") && summary["snapshots"].contains(name)) {
      figures_[name] = summary["snapshots"][name];
      log()->info("{}: {}", story.figures[i], summary["snapshots"][name].get<std::string>());
      emit_event("figure_written",
                 {{"scene", story.scene}, {"name", name}, {"path", figures_[name]}, {"what", story.figures[i]}});
    } else {
      log()->error("{}: {} was not taken (the run exited {})", story.scene, name, rc);
      ok_ = false;
    }
  }
  runs_[story.scene] = summary.is_object() ? summary : nlohmann::json();
  if (rc != 0) ok_ = false;
}

Status StoryTeller::tell(const Story& story) {
  const fs::path dir = p_.scratch / story.scene;
  std::error_code ec;
  fs::create_directories(dir / "state", ec);
  if (story.pointer_calibrated) {
    if (auto seeded = seed_pointer(dir / "state"); !seeded) {
      log()->error("{}: {}", story.scene, seeded.error().message);
      ok_ = false;
      return {};
    }
    log()->info("{}: the demo's state holds the emulated pointer's calibration (tip {:.0f} mm)", story.scene,
                1e3 * kDemoTip.norm());
    emit_event("pointer_seeded", {{"scene", story.scene}, {"tip_mm", 1e3 * kDemoTip.norm()}});
  }
  const fs::path video = p_.out / (story.scene + ".mp4");
  if (auto ok = write_files(story, dir, video); !ok) return ok;
  log()->info("{}: {} ...", story.scene, story.figures.front());
  emit_event("scene_started", {{"scene", story.scene}, {"occlusion", name_of(story.occlusion)}});
  const int rc = run_child(argv_of(story, dir), dir / "summary.json");
  // The run's own events go into the demo's stream, each marked with its scene.
  if (events_open())
    if (auto forwarded = forward_events(dir / "events.jsonl", {{"scene", story.scene}}); !forwarded)
      log()->error("{}: the run's events: {}", story.scene, forwarded.error().message);
  auto text = read_file(dir / "summary.json");
  collect(story, nlohmann::json::parse(text ? *text : std::string(), nullptr, false), rc);
  if (!p_.window) videos_[story.scene] = video.string();
  emit_event("scene_done", {{"scene", story.scene}, {"exit_code", rc}, {"summary", runs_[story.scene]},
                            {"video", p_.window ? nlohmann::json() : nlohmann::json(video.string())}});
  return {};
}

int command_demo(const DemoRequest& r, const Settings& settings) {
  std::vector<Story> chosen;
  for (const Story& s : stories())
    if (r.scene == "all" || r.scene == s.scene) chosen.push_back(s);
  if (chosen.empty()) {
    log()->error("--scene must be table, doorway, wall or all, not '{}'", r.scene);
    return 2;
  }
  auto places = demo_places(r);
  if (!places) {
    log()->error("{}", places.error().message);
    return 1;
  }
  const fs::path out = places->out, scratch = places->scratch;
  log()->info("the paper's story on emulated devices, {}: {} scene(s), figures to {}",
              places->window ? "in a window" : "headless", chosen.size(), out.string());
  emit_event("started",
             {{"command", "demo"}, {"scenes", chosen.size()}, {"out", out.string()}, {"window", places->window}});
  StoryTeller teller(r, settings, std::move(*places));
  for (const Story& story : chosen) {
    if (auto told = teller.tell(story); !told) {
      log()->error("{}", told.error().message);
      return 1;
    }
  }
  std::error_code ec;
  fs::remove_all(scratch, ec);
  const nlohmann::json result = teller.result();
  emit_event("stopped", {{"command", "demo"}, {"summary", result}});
  std::cout << result.dump(2) << "\n";
  (teller.ok() ? log()->info("demo done: the figures and videos are in {}", out.string())
               : log()->error("demo FAILED: see above"));
  return teller.ok() ? 0 : 1;
}

}  // namespace

void add_demo_command(CLI::App& app, const std::function<void(CLI::App*, Action)>& set_action) {
  auto r = std::make_shared<DemoRequest>();
  auto* c = app.add_subcommand("demo", "the appliance on emulated devices, playing the paper's figures");
  c->add_option("--scene", r->scene, "table, doorway, wall or all")->capture_default_str();
  c->add_flag("--headless", r->headless, "write the figures and videos even when a display exists");
  c->add_option("--out", r->out, "where the figures (fig-*.png) and videos (SCENE.mp4) go")->capture_default_str();
  add_enum_option(*c, "--output", r->output,
                  "composite (video and virtual objects), the keyed signal for a mixer: luma (on black) or alpha "
                  "(the figures' PNGs keep it), or the depth view");
  c->add_option("--max-s", r->max_s, "give up on a scene after this many seconds")
      ->check(CLI::Range(5.0, 3600.0))->capture_default_str();
  set_action(c, [r](const Settings& s) { return command_demo(*r, s); });
}

}  // namespace arkiosk::app
