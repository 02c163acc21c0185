// Frame cost of the compositor on this machine's GPU (llvmpipe here), camera upload and
// read-back included, at 640x480, 1280x720 and 1920x1080:
//   <size>_<mode>/baseline   passthrough: the camera image and a 100k-triangle virtual
//                            scene, no occlusion
//   <size>_model/arkiosk     + a real box drawn depth-only (model-based occlusion)
//   <size>_depth/arkiosk     + a depth map through gl_FragDepth (depth-based occlusion)
//   1280x720_depth_nv12/*    the same with the camera frame as NV12 (converted in the shader)
//   1280x720_depth_soft/*    depth-based occlusion with soft edges
// The ratio column is the cost of occlusion: each mode against passthrough at the same
// size, in the same run.
// The paper (1995): model-based occlusion over 15 fps; a depth map into the Z-buffer 1-2 fps.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <memory>
#include <random>

#include "arkiosk/render/compositor.hpp"
#include "arkiosk/render/gl_context.hpp"

namespace arkiosk::render {
namespace {

HeadlessGl* gl() {
  static std::unique_ptr<HeadlessGl> context = [] {
    auto c = HeadlessGl::create();
    if (!c) {
      std::fprintf(stderr, "render_bench: %s\n", c.error().message.c_str());
      return std::unique_ptr<HeadlessGl>();
    }
    std::printf("renderer: %s\n", (*c)->renderer().c_str());
    std::printf("the paper (1995): model-based occlusion over 15 fps, a depth map into the Z-buffer 1-2 fps\n");
    return std::move(*c);
  }();
  return context.get();
}

enum class Mode { passthrough, model, depth };

struct Case {
  Mode mode;
  int width, height;
  bool nv12 = false, soft = false;
};

void Frame_(benchmark::State& state, Case run) {
  const Mode mode = run.mode;
  const int width = run.width, height = run.height;
  if (gl() == nullptr) return state.SkipWithError("no EGL/GLES context");
  const ImageSize size{width, height};
  Intrinsics k;
  k.fx = k.fy = 0.8 * width;
  k.cx = 0.5 * width;
  k.cy = 0.5 * height;
  auto c = Compositor::create(k, size, {0.1, 10.0});
  if (!c) return state.SkipWithError(c.error().message.c_str());
  RgbImage video{size, std::vector<std::uint8_t>(static_cast<std::size_t>(3 * width * height))};
  std::mt19937 rng(1);
  for (auto& b : video.rgb) b = static_cast<std::uint8_t>(rng());
  std::vector<std::uint8_t> nv12(static_cast<std::size_t>(width * height * 3 / 2));
  for (auto& b : nv12) b = static_cast<std::uint8_t>(rng());
  VideoFrame camera_nv12;
  camera_nv12.format = PixelFormat::nv12;
  camera_nv12.size = size;
  camera_nv12.planes = {VideoPlane{nv12.data(), width}, VideoPlane{nv12.data() + width * height, width}, VideoPlane{}};
  // The real world: a wall at 2 m tilted away, and a box in front of it.
  DepthMap depth{size, std::vector<float>(static_cast<std::size_t>(width * height))};
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u)
      depth.z_m[static_cast<std::size_t>(v * width + u)] = static_cast<float>(2.0 + 0.5 * u / width);
  const std::size_t box = (*c)->add_mesh(make_box(Vec3(0.4, 0.4, 0.4)));
  const std::size_t sphere = (*c)->add_mesh(make_sphere(0.3, 158, 316));  // 99,856 triangles
  Frame f;
  f.mode = OutputMode::composite;
  f.video = run.nv12 ? camera_nv12 : view_of(video);
  f.edges = run.soft ? OcclusionEdge::soft : OcclusionEdge::hard;
  f.occlusion = mode == Mode::model ? Occlusion::model : mode == Mode::depth ? Occlusion::depth : Occlusion::none;
  f.depth = &depth;
  f.real = {{box, make_transform(Quat::Identity(), Vec3(-0.1, 0.0, 1.6))}};
  f.virtual_objects = {{sphere, make_transform(Quat::Identity(), Vec3(0.1, 0.05, 1.9)), Vec3(0.8, 0.4, 0.2)}};
  for (auto _ : state) {
    if (!(*c)->render(f)) return state.SkipWithError("render failed");
    benchmark::DoNotOptimize((*c)->read_rgba());  // waits for the GPU: the whole frame
  }
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void register_all() {
  for (const auto& [w, h] : {std::pair{640, 480}, std::pair{1280, 720}, std::pair{1920, 1080}}) {
    const std::string size = std::to_string(w) + "x" + std::to_string(h);
    for (const char* kind : {"model", "depth"}) {
      benchmark::RegisterBenchmark((size + "_" + kind + "/baseline").c_str(),
                                   [w = w, h = h](benchmark::State& s) { Frame_(s, {Mode::passthrough, w, h}); })
          ->Unit(benchmark::kMillisecond)->UseRealTime();
      const Mode mode = std::string(kind) == "model" ? Mode::model : Mode::depth;
      benchmark::RegisterBenchmark((size + "_" + kind + "/arkiosk").c_str(),
                                   [w = w, h = h, mode](benchmark::State& s) { Frame_(s, {mode, w, h}); })
          ->Unit(benchmark::kMillisecond)->UseRealTime();
    }
  }
  for (const bool nv12 : {true, false}) {
    const std::string name = nv12 ? "1280x720_depth_nv12" : "1280x720_depth_soft";
    benchmark::RegisterBenchmark((name + "/baseline").c_str(), [nv12](benchmark::State& s) {
      Frame_(s, {Mode::passthrough, 1280, 720, nv12, false});
    })->Unit(benchmark::kMillisecond)->UseRealTime();
    benchmark::RegisterBenchmark((name + "/arkiosk").c_str(), [nv12](benchmark::State& s) {
      Frame_(s, {Mode::depth, 1280, 720, nv12, !nv12});
    })->Unit(benchmark::kMillisecond)->UseRealTime();
  }
}

const bool registered = (register_all(), true);

}  // namespace
}  // namespace arkiosk::render
