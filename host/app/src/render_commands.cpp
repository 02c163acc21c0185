#include "arkiosk/app/render_commands.hpp"

#include <memory>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "arkiosk/core/log.hpp"
#include "arkiosk/render/compositor.hpp"
#include "arkiosk/render/depth_map_io.hpp"
#include "arkiosk/render/gl_context.hpp"
#include "arkiosk/render/scene.hpp"

namespace arkiosk::app {
namespace {

struct RenderRequest {
  std::string scene, out, mode = "model", output = "composite";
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

Result<Loaded> load(const std::string& path) {
  Loaded l;
  auto scene = render::load_scene(path);
  if (!scene) return tl::unexpected(scene.error());
  l.scene = std::move(*scene);
  auto gl = render::HeadlessGl::create();
  if (!gl) return tl::unexpected(gl.error());
  l.gl = std::move(*gl);
  auto c = render::Compositor::create(l.scene.intrinsics, l.scene.size, l.scene.clip);
  if (!c) return tl::unexpected(c.error());
  l.compositor = std::move(*c);
  const Transform T_camera_world = l.scene.T_world_camera.inverse();
  for (const auto& o : l.scene.real)
    l.real.push_back({l.compositor->add_mesh(o.mesh), T_camera_world * o.T_world_object, o.colour});
  for (const auto& o : l.scene.virtual_objects)
    l.virtual_objects.push_back({l.compositor->add_mesh(o.mesh), T_camera_world * o.T_world_object, o.colour});
  return l;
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

int render_frame(const RenderRequest& r) {
  auto loaded = load(r.scene);
  if (!loaded) return failed(loaded.error());
  Loaded& l = *loaded;
  render::Frame f;
  if (r.mode == "model") f.occlusion = render::Occlusion::model;
  else if (r.mode == "depth") f.occlusion = render::Occlusion::depth;
  else if (r.mode == "none") f.occlusion = render::Occlusion::none;
  else return failed({Errc::invalid_argument, "--mode must be model, depth or none, not '" + r.mode + "'"});
  if (r.output == "composite") f.mode = render::OutputMode::composite;
  else if (r.output == "luma") f.mode = render::OutputMode::luma_key;
  else if (r.output == "alpha") f.mode = render::OutputMode::alpha_key;
  else return failed({Errc::invalid_argument, "--output must be composite, luma or alpha, not '" + r.output + "'"});
  std::optional<render::RgbImage> video;
  if (l.scene.video) {
    auto v = load_video(*l.scene.video, l.scene.size);
    if (!v) return failed(v.error());
    video = std::move(*v);
    f.video = render::view_of(*video);
  }
  render::DepthMap depth;
  if (f.occlusion == render::Occlusion::depth) {
    if (l.scene.depth_map) {
      auto d = render::read_depth_map(*l.scene.depth_map);
      if (!d) return failed(d.error());
      depth = std::move(*d);
    } else {
      log()->info("the scene has no depth map: using the real objects' artificial one (paper, 4.2)");
      auto d = render::artificial_depth_map(*l.compositor, l.real);
      if (!d) return failed(d.error());
      depth = std::move(*d);
    }
    f.depth = &depth;
  }
  f.real = l.real;
  f.virtual_objects = l.virtual_objects;
  if (auto ok = l.compositor->render(f); !ok) return failed(ok.error());
  const auto rgba = l.compositor->read_rgba();
  cv::Mat image(l.scene.size.height, l.scene.size.width, CV_8UC4, const_cast<std::uint8_t*>(rgba.data())), bgra;
  cv::cvtColor(image, bgra, cv::COLOR_RGBA2BGRA);
  if (!cv::imwrite(r.out, bgra)) return failed({Errc::io, r.out + ": cannot write the image (PNG)"});
  log()->info("{}x{} {} frame, {} occlusion, on {}: {}", l.scene.size.width, l.scene.size.height, r.output,
              r.mode, l.gl->renderer(), r.out);
  return 0;
}

int render_depth(const RenderRequest& r) {
  auto loaded = load(r.scene);
  if (!loaded) return failed(loaded.error());
  if (loaded->real.empty()) return failed({Errc::invalid_argument, r.scene + ": no real objects to take depth from"});
  auto d = render::artificial_depth_map(*loaded->compositor, loaded->real);
  if (!d) return failed(d.error());
  if (auto ok = render::write_depth_map(*d, r.out); !ok) return failed(ok.error());
  std::size_t with_data = 0;
  for (float z : d->z_m) with_data += z > 0;
  log()->info("{}x{} depth map of {} real object(s), {} pixels with data: {}", d->size.width, d->size.height,
              loaded->real.size(), with_data, r.out);
  return 0;
}

}  // namespace

void add_render_commands(CLI::App& render, const std::function<void(CLI::App*, Action)>& set_action) {
  auto frame = std::make_shared<RenderRequest>();
  auto* f = render.add_subcommand("frame", "render one composed frame headless to a PNG");
  f->add_option("--scene", frame->scene, "the scene file (JSON)")->required()->check(CLI::ExistingFile);
  f->add_option("--mode", frame->mode, "occlusion: model, depth or none")->capture_default_str();
  f->add_option("--output", frame->output, "composite, luma (key) or alpha (key)")->capture_default_str();
  f->add_option("--out", frame->out, "the PNG to write")->required();
  set_action(f, [frame](const Settings&) { return render_frame(*frame); });

  auto depth = std::make_shared<RenderRequest>();
  auto* d = render.add_subcommand("depth", "render the real objects' depth map (the paper's artificial depth map)");
  d->add_option("--scene", depth->scene, "the scene file (JSON)")->required()->check(CLI::ExistingFile);
  d->add_option("--out", depth->out, "the depth map: .png (16-bit mm) or .akd (float32 m)")->required();
  set_action(d, [depth](const Settings&) { return render_depth(*depth); });
}

}  // namespace arkiosk::app
