// Frame cost of the compositor on this machine's GPU (llvmpipe here), camera upload and
// read-back included, at 640x480, 1280x720 and 1920x1080:
//   <size>_<mode>/baseline   passthrough: the camera image and a 100k-triangle virtual
//                            scene, no occlusion
//   <size>_model/arkiosk     + a real box drawn depth-only (model-based occlusion)
//   <size>_depth/arkiosk     + a depth map through gl_FragDepth (depth-based occlusion)
//   1280x720_depth_nv12/*    the same with the camera frame as NV12 (converted in the shader)
//   1280x720_depth_soft/*    depth-based occlusion with soft edges
//   1280x720_pbr_shadows/*   a 100k-triangle textured PBR glTF model instead of the
//                            sphere: passthrough against depth-based occlusion and shadows
//   1280x720_pbr_1m/*        a 1M-triangle glTF model, passthrough against depth-based
//                            occlusion and shadows, drawn at the level of detail its size
//                            on screen needs; gltf_1m_load: reading it and adding it
// The ratio column is the cost of occlusion: each mode against passthrough at the same
// size, in the same run.
// The paper (1995): model-based occlusion over 15 fps; a depth map into the Z-buffer 1-2 fps.
#include <benchmark/benchmark.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <random>

#include "../tests/render/gltf_truth.hpp"
#include "arkiosk/core/time.hpp"
#include "arkiosk/render/compositor.hpp"
#include "arkiosk/render/gl_context.hpp"
#include "arkiosk/render/gltf.hpp"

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
  int gltf_rings = 0;  // a glTF sphere of 4 rings^2 triangles (158: 99,856; 500: 1M), textured PBR, with shadows
};

// A textured PBR sphere as a .glb (base colour, metallic-roughness and normal
// textures, written as PPM images beside it), read back by load_gltf.
Result<GltfModel> gltf_sphere(int rings) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("arkiosk-render-bench-" + std::to_string(rings));
  fs::create_directories(dir);
  const Mesh sphere = make_sphere(0.3, rings, 2 * rings);
  std::vector<Eigen::Vector2f> uv;
  for (int r = 0; r <= rings; ++r)
    for (int k = 0; k <= 2 * rings; ++k) uv.emplace_back(static_cast<float>(k) / static_cast<float>(2 * rings), static_cast<float>(r) / static_cast<float>(rings));
  const auto image = [&](const char* name, auto texel) {
    std::string bytes = "P6\n256 256\n255\n";
    for (int y = 0; y < 256; ++y)
      for (int x = 0; x < 256; ++x) {
        const auto c = texel(x, y);
        bytes.append({static_cast<char>(c[0]), static_cast<char>(c[1]), static_cast<char>(c[2])});
      }
    std::ofstream(dir / name, std::ios::binary) << bytes;
  };
  image("base.ppm", [](int x, int y) { return ((x / 32 + y / 32) % 2) ? std::array<int, 3>{200, 60, 40} : std::array<int, 3>{230, 220, 200}; });
  image("mr.ppm", [](int x, int) { return std::array<int, 3>{0, 60 + x / 2, (x / 64) % 2 ? 255 : 0}; });
  image("normal.ppm", [](int x, int) { return std::array<int, 3>{128 + static_cast<int>(60 * std::sin(x * 0.2)), 128, 230}; });
  nlohmann::json material = {{"pbrMetallicRoughness",
                              {{"baseColorTexture", {{"index", 0}}}, {"metallicRoughnessTexture", {{"index", 1}}}}},
                             {"normalTexture", {{"index", 2}}}};
  std::vector<unsigned char> bin;
  nlohmann::json doc = test::gltf_of(sphere, Transform::Identity(), Vec3::Ones(), material, &uv, &bin);
  doc["images"] = {{{"uri", "base.ppm"}}, {{"uri", "mr.ppm"}}, {{"uri", "normal.ppm"}}};
  doc["textures"] = {{{"source", 0}}, {{"source", 1}}, {{"source", 2}}};
  return load_gltf(test::write_glb(dir / "sphere.glb", doc, std::move(bin)));
}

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
  std::size_t sphere = 0;
  if (run.gltf_rings > 0) {
    static std::map<int, GltfModel> models;  // written and read once a run, not per case
    if (!models.count(run.gltf_rings)) {
      auto m = gltf_sphere(run.gltf_rings);
      if (!m) return state.SkipWithError(m.error().message.c_str());
      models[run.gltf_rings] = std::move(*m);
    }
    sphere = (*c)->add_mesh(models[run.gltf_rings].mesh, &models[run.gltf_rings].look);
    (*c)->finish_levels();  // the steady state: the levels that keep topology are in
  } else {
    sphere = (*c)->add_mesh(make_sphere(0.3, 158, 316));  // 99,856 triangles
  }
  Frame f;
  f.shadows.enabled = run.gltf_rings > 0;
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

// Reading a 1M-triangle glTF (load_gltf) and adding it to a compositor (its levels of
// detail built): what the appliance does once per model at start.
void Gltf1mLoad(benchmark::State& state) {
  if (gl() == nullptr) return state.SkipWithError("no EGL/GLES context");
  auto written = gltf_sphere(500);  // writes the file; the loop reads it again
  if (!written) return state.SkipWithError(written.error().message.c_str());
  const auto file = std::filesystem::temp_directory_path() / "arkiosk-render-bench-500" / "sphere.glb";
  Intrinsics k;
  k.fx = k.fy = 1024;
  k.cx = 640;
  k.cy = 360;
  auto c = Compositor::create(k, {1280, 720}, {0.1, 10.0});
  if (!c) return state.SkipWithError(c.error().message.c_str());
  double read_s = 0, refine_s = 0;
  for (auto _ : state) {
    const TimeNs t0 = monotonic_ns();
    auto m = load_gltf(file);
    if (!m) return state.SkipWithError(m.error().message.c_str());
    read_s += static_cast<double>(monotonic_ns() - t0) * 1e-9;
    benchmark::DoNotOptimize((*c)->add_mesh(m->mesh, &m->look));
    state.counters["triangles"] = static_cast<double>(m->mesh.triangles());
    // The levels that keep topology, built on a worker after the load: not part of it,
    // but waited for, so that the next load does not share the cores with it.
    state.PauseTiming();
    const TimeNs t1 = monotonic_ns();
    (*c)->finish_levels();
    refine_s += static_cast<double>(monotonic_ns() - t1) * 1e-9;
    state.ResumeTiming();
  }
  state.counters["read_s"] = read_s / static_cast<double>(state.iterations());
  state.counters["refine_s"] = refine_s / static_cast<double>(state.iterations());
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
  for (const auto& [name, rings] : {std::pair{"1280x720_pbr_shadows", 158}, std::pair{"1280x720_pbr_1m", 500}}) {
    benchmark::RegisterBenchmark((std::string(name) + "/baseline").c_str(), [rings = rings](benchmark::State& s) {
      Frame_(s, {Mode::passthrough, 1280, 720, false, false, rings});
    })->Unit(benchmark::kMillisecond)->UseRealTime();
    benchmark::RegisterBenchmark((std::string(name) + "/arkiosk").c_str(), [rings = rings](benchmark::State& s) {
      Frame_(s, {Mode::depth, 1280, 720, false, false, rings});
    })->Unit(benchmark::kMillisecond)->UseRealTime();
  }
  benchmark::RegisterBenchmark("gltf_1m_load", Gltf1mLoad)->Unit(benchmark::kMillisecond)->UseRealTime();
}

const bool registered = (register_all(), true);

}  // namespace
}  // namespace arkiosk::render
