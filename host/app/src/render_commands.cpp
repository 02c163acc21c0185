#include "arkiosk/app/render_commands.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <csignal>
#include <iostream>
#include <memory>
#include <numbers>
#include <optional>

#include <nlohmann/json.hpp>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "arkiosk/app/camera_commands.hpp"
#include "arkiosk/app/enum_option.hpp"
#include "arkiosk/runtime/runtime.hpp"
#include "arkiosk/core/log.hpp"
#include "arkiosk/display/display.hpp"
#include "arkiosk/render/compositor.hpp"
#include "arkiosk/render/gl_context.hpp"
#include "arkiosk/render/model_depth_source.hpp"
#include "arkiosk/render/scene.hpp"
#include "arkiosk/render/world_view.hpp"
#include "arkiosk/world/depth_map_io.hpp"

namespace arkiosk::app {
namespace {

// What a render verb was asked for. Empty strings and unset values come from the
// configuration's [render] and [display] tables.
struct RenderRequest {
  std::string scene, out;
  std::optional<render::Occlusion> occlusion;
  std::optional<render::OutputMode> output;
  std::optional<render::OcclusionEdge> edges;
  std::optional<double> depth_bias;
  bool wireframe = false, bounds = false;
  // render show
  std::optional<DisplayBackend> display;
  std::string device, connector, display_mode, frames_pattern, video;
  std::string camera;  // a camera source for the background (see open_camera_source)
  int frames = 300;
  double spin_deg = 0.0;
};

auto log() { return logger("render"); }

int failed(const Error& e) {
  log()->error("{}", e.message);
  return 1;
}

// The scene on the GPU: every mesh uploaded, every pose put in the camera's frame.
struct Loaded {
  render::Scene scene;
  std::unique_ptr<render::HeadlessGl> gl;
  std::unique_ptr<render::Compositor> compositor;
  std::vector<render::Instance> real, virtual_objects;
};

// Uploads the scene to the current GL context; with `gl` it is a headless one it keeps.
Result<Loaded> load(render::Scene scene, std::unique_ptr<render::HeadlessGl> gl) {
  Loaded l;
  l.scene = std::move(scene);
  l.gl = std::move(gl);
  auto c = render::Compositor::create(l.scene.intrinsics, l.scene.size, l.scene.clip);
  if (!c) return tl::unexpected(c.error());
  l.compositor = std::move(*c);
  const Transform T_camera_world = l.scene.T_world_camera.inverse();
  for (const auto& o : l.scene.real)
    l.real.push_back({l.compositor->add_mesh(o.mesh), T_camera_world * o.T_world_object, o.colour, false, o.material});
  for (const auto& o : l.scene.virtual_objects)
    l.virtual_objects.push_back(
        {l.compositor->add_mesh(o.mesh, o.look.get()), T_camera_world * o.T_world_object, o.colour, false, o.material});
  return l;
}

// The scene file, on a headless context of its own.
Result<Loaded> load(const std::string& path) {
  auto scene = render::load_named_scene(path, scenes_dir());
  if (!scene) return tl::unexpected(scene.error());
  auto gl = render::HeadlessGl::create();
  if (!gl) return tl::unexpected(gl.error());
  return load(std::move(*scene), std::move(*gl));
}

Result<render::RgbImage> load_video(const std::filesystem::path& path, ImageSize size) {
  const cv::Mat bgr = cv::imread(path.string(), cv::IMREAD_COLOR);
  if (bgr.empty()) return fail(Errc::io, path.string() + ": cannot read the camera image");
  if (bgr.cols != size.width || bgr.rows != size.height) {
    return fail(Errc::invalid_argument, path.string() + " is " + std::to_string(bgr.cols) + "x" +
                                            std::to_string(bgr.rows) + " but the camera is " +
                                            std::to_string(size.width) + "x" + std::to_string(size.height));
  }
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  render::RgbImage out{size, std::vector<std::uint8_t>(rgb.datastart, rgb.dataend)};
  return out;
}

// The frame's options from the request, the rest from the configuration.
void choose_options(const RenderRequest& r, const Settings& s, render::Frame& f) {
  f.occlusion = r.occlusion.value_or(s.render_occlusion);
  f.mode = r.output.value_or(s.render_output);
  f.edges = r.edges.value_or(s.render_edges);
  f.depth_bias_per_m = r.depth_bias.value_or(s.render_depth_bias_per_m);
  f.soft.ramp_fraction = s.render_soft_ramp;
  f.shadows.enabled = s.render_shadows;
  f.shadows.opacity = s.render_shadow_opacity;
  f.wireframe_real = r.wireframe || s.render_wireframe_real;
  const bool bounds = r.bounds || s.render_show_bounds;
  for (auto& v : f.virtual_objects) v.show_bounds = bounds;
}

// A frame of the scene with everything it points to, kept at stable addresses.
struct PreparedFrame {
  render::Frame frame;
  std::optional<render::RgbImage> video;
  render::DepthMap depth;
};

Result<std::unique_ptr<PreparedFrame>> prepare_frame(Loaded& l, const RenderRequest& r, const Settings& s) {
  auto p = std::make_unique<PreparedFrame>();
  render::Frame& f = p->frame;
  f.real = l.real;
  f.virtual_objects = l.virtual_objects;
  // A still frame has no time to smooth over: the configured light (light.intensity and
  // light.temperature_k), as the appliance uses before its first camera frame.
  f.lighting = render::fixed_light(render::room_lighting(l.scene.T_world_camera.linear().transpose()), s.light_intensity,
                                   s.light_temperature_k);
  choose_options(r, s, f);
  if (!r.camera.empty()) {
    // The camera gives every frame's background (render show --camera): no still image.
  } else if (l.scene.video) {
    auto v = load_video(*l.scene.video, l.scene.size);
    if (!v) return tl::unexpected(v.error());
    p->video = std::move(*v);
    f.video = render::view_of(*p->video);
  } else if (!l.scene.real.empty() && f.mode == render::OutputMode::composite) {
    // No camera image: the camera's view of the scene's real world stands in for it.
    auto world = render::WorldRenderer::create(l.scene);
    if (!world) return tl::unexpected(world.error());
    auto view = (*world)->render(l.scene.T_world_camera);
    if (!view) return tl::unexpected(view.error());
    p->video = std::move(view->colour);
    f.video = render::view_of(*p->video);
  }
  if (f.occlusion == render::Occlusion::depth) {
    if (l.scene.depth_map) {
      auto d = world::read_depth_map(*l.scene.depth_map);
      if (!d) return tl::unexpected(d.error());
      p->depth = std::move(*d);
    } else {
      log()->info("the scene has no depth map: using the real objects' artificial one (paper, 4.2)");
      auto d = render::artificial_depth_map(*l.compositor, l.real);
      if (!d) return tl::unexpected(d.error());
      p->depth = std::move(*d);
    }
    f.depth = &p->depth;
  }
  return p;
}

int render_frame(const RenderRequest& r, const Settings& s) {
  auto loaded = load(r.scene);
  if (!loaded) return failed(loaded.error());
  Loaded& l = *loaded;
  auto prepared = prepare_frame(l, r, s);
  if (!prepared) return failed(prepared.error());
  const render::Frame& f = (*prepared)->frame;
  if (auto ok = l.compositor->render(f); !ok) return failed(ok.error());
  const auto rgba = l.compositor->read_rgba();
  cv::Mat image(l.scene.size.height, l.scene.size.width, CV_8UC4, const_cast<std::uint8_t*>(rgba.data())), bgra;
  cv::cvtColor(image, bgra, cv::COLOR_RGBA2BGRA);
  if (!cv::imwrite(r.out, bgra)) return failed({Errc::io, r.out + ": cannot write the image (PNG)"});
  log()->info("{}x{} frame, output {}, {} occlusion ({} edges), on {}: {}", l.scene.size.width, l.scene.size.height,
              name_of(f.mode), name_of(f.occlusion), name_of(f.edges),
              l.gl ? l.gl->renderer() : std::string("the display's GPU"), r.out);
  return 0;
}

int render_depth(const RenderRequest& r) {
  auto loaded = load(r.scene);
  if (!loaded) return failed(loaded.error());
  if (loaded->real.empty()) return failed({Errc::invalid_argument, r.scene + ": no real objects to take depth from"});
  auto d = render::artificial_depth_map(*loaded->compositor, loaded->real);
  if (!d) return failed(d.error());
  if (auto ok = world::write_depth_map(*d, r.out); !ok) return failed(ok.error());
  std::size_t with_data = 0;
  for (float z : d->z_m) with_data += z > 0;
  log()->info("{}x{} depth map of {} real object(s), {} pixels with data: {}", d->size.width, d->size.height,
              loaded->real.size(), with_data, r.out);
  return 0;
}

void add_frame_options(CLI::App& cmd, RenderRequest& r) {
  add_enum_option(cmd, "--mode", r.occlusion, "occlusion (default: render.occlusion)");
  add_enum_option(cmd, "--output", r.output, "the output: a composite, a key, or the depth view (default: render.output)");
  add_enum_option(cmd, "--edges", r.edges, "occlusion edges (default: render.edges)");
  cmd.add_option("--depth-bias", r.depth_bias, "depth-based: push the real surface back by this fraction of Z")
      ->check(CLI::Range(0.0, 0.5));
  cmd.add_flag("--wireframe", r.wireframe, "draw the real models as a wireframe");
  cmd.add_flag("--bounds", r.bounds, "draw the virtual objects' bounding boxes");
}

// Renders the scene on a display for a number of frames and reports the timing: the
// on-board check of the KMS output (hil/display/kms_check.sh) and the developer's window.
std::atomic<bool> stop_requested{false};
extern "C" void request_stop(int) { stop_requested = true; }

// A camera gives the background instead of the scene's still image: its frames go to
// the compositor as they are (no copy), one new frame per displayed frame. Null without --camera.
Result<std::unique_ptr<camera::FrameSource>> background_camera(const RenderRequest& r, const Settings& s,
                                                               const display::Display& screen, ImageSize size) {
  if (r.camera.empty()) return std::unique_ptr<camera::FrameSource>();
  auto camera = open_camera_source(r.camera, s, &screen);
  if (!camera) return tl::unexpected(camera.error());
  const ImageSize got = (*camera)->size();
  if (got.width != size.width || got.height != size.height)
    return fail(Errc::invalid_argument, fmt::format("the camera ({}) gives {}x{} frames; scene {} is {}x{}",
                                                    (*camera)->describe(), got.width, got.height, r.scene, size.width,
                                                    size.height));
  return camera;
}

// What `render show` prints: the display's timing, and how the camera's frames got in.
nlohmann::json show_timing(const display::Display& screen, const camera::FrameSource* camera,
                           std::vector<double> frame_ms, const render::Compositor& compositor) {
  std::sort(frame_ms.begin(), frame_ms.end());
  const double median = frame_ms.empty() ? 0.0 : frame_ms[frame_ms.size() / 2];
  const display::PresentStats st = screen.stats();
  nlohmann::json j = {{"display", screen.describe()},       {"frames", st.frames},
                      {"camera", camera ? camera->describe() : std::string("none (the scene's own image)")},
                      {"frame_ms_median", median},          {"interval_ms_mean", st.interval_ms_mean},
                      {"interval_ms_max", st.interval_ms_max}, {"wait_ms_max", st.wait_ms_max},
                      {"late", st.late}};
  if (camera) j["camera_frames"] = video_path_json(compositor.video_path());
  log()->info("{} frames on {}: render + present median {:.2f} ms, interval mean {:.2f} ms, max {:.2f} ms, {} late",
              st.frames, screen.describe(), median, st.interval_ms_mean, st.interval_ms_max, st.late);
  return j;
}

// Shows the scene for r.frames frames and returns the timing as JSON.
Result<nlohmann::json> show(const RenderRequest& r, const Settings& s) {
  auto scene = render::load_named_scene(r.scene, scenes_dir());
  if (!scene) return tl::unexpected(scene.error());
  const ImageSize size = scene->size;
  DisplayChoice choice{r.display, r.device, r.connector, r.display_mode, r.frames_pattern, r.video};
  auto output = open_display(choice, size, s);
  if (!output) return tl::unexpected(output.error());
  display::Display& screen = *output->display;
  auto loaded = load(std::move(*scene), nullptr);
  if (!loaded) return tl::unexpected(loaded.error());
  Loaded& l = *loaded;
  auto prepared = prepare_frame(l, r, s);
  if (!prepared) return tl::unexpected(prepared.error());
  render::Frame& f = (*prepared)->frame;
  auto camera = background_camera(r, s, screen, size);
  if (!camera) return tl::unexpected(camera.error());
  log()->info("showing {} on {} for {} frame(s)", r.scene, screen.describe(),
              r.frames > 0 ? std::to_string(r.frames) : std::string("ever (until the window closes)"));

  // Ctrl-C or a service stop ends the run cleanly, so the display hands the screen back.
  stop_requested = false;
  std::signal(SIGINT, request_stop);
  std::signal(SIGTERM, request_stop);
  std::vector<double> frame_ms;
  const auto turn = [&](int i) {
    // Each virtual object turns about its own vertical axis, so motion shows on screen.
    const Transform spin = make_transform(
        rotation_from_rotvec(Vec3(0.0, r.spin_deg * std::numbers::pi / 180.0 * i, 0.0)), Vec3::Zero());
    for (std::size_t k = 0; k < f.virtual_objects.size(); ++k)
      f.virtual_objects[k].T_camera_object = l.virtual_objects[k].T_camera_object * spin;
  };
  for (int i = 0; r.frames == 0 || i < r.frames; ++i) {
    if (screen.close_requested() || stop_requested) break;
    turn(i);
    camera::CapturedFrame captured;  // held until the frame is presented
    if (*camera) {
      auto next = (*camera)->next(2'000'000'000);
      if (!next) return tl::unexpected(Error{next.error().code, (*camera)->describe() + ": " + next.error().message});
      captured = std::move(*next);
      f.video = captured.image;
    }
    const auto t0 = std::chrono::steady_clock::now();
    if (auto ok = l.compositor->render(f); !ok) return tl::unexpected(ok.error());
    if (auto ok = screen.present(l.compositor->framebuffer(), size); !ok) return tl::unexpected(ok.error());
    if (frame_ms.size() == 100000) frame_ms.erase(frame_ms.begin(), frame_ms.begin() + 50000);  // an endless run
    frame_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  return show_timing(screen, camera->get(), frame_ms, *l.compositor);
}

int render_show(const RenderRequest& r, const Settings& s) {
  if (r.frames == 0 && r.display.value_or(s.display_backend) != DisplayBackend::window) {
    log()->error("--frames 0 (until the window closes) needs --display window; give a number of frames");
    return 2;
  }
  auto shown = show(r, s);
  if (!shown) return failed(shown.error());
  std::cout << shown->dump(2) << "\n";
  return 0;
}

}  // namespace

void add_display_options(CLI::App& command, DisplayChoice& choice) {
  add_enum_option(command, "--display", choice.backend, "where frames go (default: display.backend)");
  command.add_option("--frames-out", choice.frames_pattern, "headless: PNG pattern with %d (default: display.frames)");
  command.add_option("--video", choice.video, "headless: .mp4, .mkv or .avi to write (default: display.video)");
}

Result<nlohmann::json> show_over_camera(const std::string& scene, const std::string& camera, int frames,
                                        const std::string& frames_pattern, const Settings& s) {
  RenderRequest r;
  r.scene = scene;
  r.camera = camera;
  r.frames = frames;
  r.display = DisplayBackend::headless;
  r.frames_pattern = frames_pattern;
  return show(r, s);
}

void add_render_commands(CLI::App& render, const std::function<void(CLI::App*, Action)>& set_action) {
  auto frame = std::make_shared<RenderRequest>();
  auto* f = render.add_subcommand("frame", "render one composed frame headless to a PNG");
  f->add_option("--scene", frame->scene, "the scene file (JSON), or table, doorway or wall")->required();
  add_frame_options(*f, *frame);
  f->add_option("--out", frame->out, "the PNG to write")->required();
  set_action(f, [frame](const Settings& s) { return render_frame(*frame, s); });

  auto depth = std::make_shared<RenderRequest>();
  auto* d = render.add_subcommand("depth", "render the real objects' depth map (the paper's artificial depth map)");
  d->add_option("--scene", depth->scene, "the scene file (JSON), or table, doorway or wall")->required();
  d->add_option("--out", depth->out, "the depth map: .png (16-bit mm) or .akd (float32 m)")->required();
  set_action(d, [depth](const Settings&) { return render_depth(*depth); });

  auto show = std::make_shared<RenderRequest>();
  auto* sh = render.add_subcommand("show", "render a scene on a display (KMS, window or files) and report timing");
  sh->add_option("--scene", show->scene, "the scene file (JSON), or table, doorway or wall")->required();
  add_frame_options(*sh, *show);
  add_enum_option(*sh, "--display", show->display, "where frames go (default: display.backend)");
  sh->add_option("--camera", show->camera,
                 "the background from a camera: libcamera[:ID], file:PATH, shm:NAME or emulated (default: the "
                 "scene's own image)");
  sh->add_option("--frames", show->frames, "how many frames; 0 runs until the window closes")
      ->check(CLI::Range(0, 1000000))->capture_default_str();
  sh->add_option("--spin", show->spin_deg, "turn the virtual objects this many degrees a frame")
      ->check(CLI::Range(-180.0, 180.0));
  sh->add_option("--device", show->device, "KMS: the DRM device (default: display.device)");
  sh->add_option("--connector", show->connector, "KMS: the connector, e.g. HDMI-A-1 (default: display.connector)");
  sh->add_option("--display-mode", show->display_mode, "KMS: auto, WxH or WxH@Hz (default: display.mode)");
  sh->add_option("--frames-out", show->frames_pattern, "headless: PNG pattern with %d (default: display.frames)");
  sh->add_option("--video", show->video, "headless: .mp4, .mkv or .avi to write (default: display.video)");
  set_action(sh, [show](const Settings& s) { return render_show(*show, s); });
}

}  // namespace arkiosk::app
