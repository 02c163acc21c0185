#include "arkiosk/app/self_check.hpp"

#include <cmath>
#include <numbers>
#include <random>
#include <thread>

#include "arkiosk/field/field.hpp"
#include "arkiosk/core/camera.hpp"
#include "arkiosk/core/depth.hpp"
#include "arkiosk/core/gl_projection.hpp"
#include "arkiosk/core/state_store.hpp"
#include "arkiosk/tracker/hid_tracker.hpp"
#include "arkiosk/tracker/stream.hpp"

namespace arkiosk::app {
namespace {

// Eq. 1 against the GL projection on points spread through the view frustum.
nlohmann::json check_projection(const CameraModel& camera, const Mat4& projection,
                                ClipRange clip) {
  std::mt19937 rng(1995);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  double worst = 0.0;
  const int n = 10000;
  for (int i = 0; i < n; ++i) {
    const double z = clip.near_m + unit(rng) * (clip.far_m - clip.near_m);
    const Vec2 pixel(unit(rng) * camera.size().width - 0.5,
                     unit(rng) * camera.size().height - 0.5);
    const Vec3 p = *camera.unproject(pixel, z);
    const Vec2 eq1 = *camera.project(p);
    const Vec3 window = *clip_to_window(projection, p, camera.size());
    worst = std::max(worst, (window_to_pixel(window.head<2>(), camera.size()) - eq1).norm());
  }
  // A point below the optical axis (y down) must land below the centre row, which in
  // GL's bottom-left window coordinates is a smaller y.
  const Vec3 below(0.0, 0.1, 1.0);
  const bool row_down = camera.project(below)->y() > camera.intrinsics().cy &&
                        clip_to_window(projection, below, camera.size())->y() <
                            0.5 * camera.size().height;
  return {{"points", n}, {"max_error_px", worst}, {"row_down", row_down},
          {"ok", worst < 1e-6 && row_down}};
}

nlohmann::json check_depth(ClipRange clip, DepthBits bits) {
  double worst = 0.0;
  const int n = 1000;
  for (int i = 0; i < n; ++i) {
    const double z = clip.near_m + (clip.far_m - clip.near_m) * i / (n - 1);
    const double back = window_depth_to_z(z_to_window_depth(z, clip), clip);
    worst = std::max(worst, std::abs(back - z) / z);
  }
  // How finely the hardware resolves Z at a distance: the size of one buffer step there.
  const auto step_mm = [&](double z) -> nlohmann::json {
    if (z < clip.near_m || z > clip.far_m) return nullptr;  // not a depth this range holds
    std::uint32_t v = z_to_depth_buffer(z, bits, clip);
    if (v == z_to_depth_buffer(clip.far_m, bits, clip)) --v;  // the last step ends at far
    return 1000.0 * (depth_buffer_to_z(v + 1, bits, clip) - depth_buffer_to_z(v, bits, clip));
  };
  // Double precision loses about log10(far/near) digits in the round trip; 1e-6 is far
  // above that for every range the configuration allows.
  return {{"max_relative_error", worst},
          {"depth_bits", static_cast<int>(bits)},
          {"step_mm_at_1m", step_mm(1.0)},
          {"step_mm_at_mid", step_mm(0.5 * (clip.near_m + clip.far_m))},
          {"ok", worst < 1e-6}};
}

nlohmann::json check_state_store(const std::filesystem::path& dir) {
  auto store = StateStore::open(dir);
  if (!store) return {{"ok", false}, {"error", store.error().message}};
  const StateDocument doc{"self_check", 1, 0, {{"pi", std::numbers::pi}, {"rows", {1, 2, 3}}}};
  if (auto saved = store->save("self-check", doc); !saved)
    return {{"ok", false}, {"error", saved.error().message}};
  auto loaded = store->load("self-check", "self_check");
  if (!loaded) return {{"ok", false}, {"error", loaded.error().message}};
  return {{"path", store->path_of("self-check").string()}, {"ok", loaded->data == doc.data}};
}

// Streams the attached tracker (the emulated one under scripts/demo) for two seconds.
nlohmann::json check_tracker() {
  auto found = tracker::list_trackers();
  if (!found) return {{"ok", false}, {"error", found.error().message}};
  if (found->empty()) {
    return {{"ok", true},
            {"skipped", "no tracker attached (scripts/demo runs arkiosk under arkiosk-emulate)"}};
  }
  tracker::StreamOptions options;
  tracker::TrackerStream stream(options);
  const double seconds = 2.0;
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  const auto s = stream.stats();
  const std::uint64_t rejected = s.rejected();
  const auto pointer = stream.history(tracker::Receiver::pointer).stats();
  return {{"serial", s.device ? s.device->serial : std::string()},
          {"seconds", seconds},
          {"reports", s.reports},
          {"rate_hz", pointer.rate_hz},
          {"lost", s.lost},
          {"rejected", rejected},
          {"latency_ms_p50", pointer.latency_p50_ms},
          {"latency_ms_p99", pointer.latency_p99_ms},
          {"status", s.status},
          {"ok", s.reports > 0 && rejected == 0}};
}

}  // namespace

Result<nlohmann::json> run_self_check(const runtime::Settings& settings,
                                      const std::filesystem::path& scratch_dir) {
  const ImageSize size{settings.camera_width, settings.camera_height};
  auto camera = CameraModel::create(field::nominal_intrinsics(size, settings.camera_hfov_deg), size);
  if (!camera) return tl::unexpected(camera.error());
  const ClipRange clip{settings.render_near_m, settings.render_far_m};
  auto projection = gl_projection(camera->intrinsics(), size, clip);
  if (!projection) return tl::unexpected(projection.error());

  auto bits = depth_bits(settings.render_depth_bits);
  if (!bits) return tl::unexpected(bits.error());
  nlohmann::json checks = {{"projection", check_projection(*camera, *projection, clip)},
                           {"depth", check_depth(clip, *bits)},
                           {"state_store", check_state_store(scratch_dir)},
                           {"tracker", check_tracker()}};
  bool ok = true;
  for (const auto& [name, check] : checks.items()) ok = ok && check.at("ok").get<bool>();
  const auto& k = camera->intrinsics();
  return nlohmann::json{
      {"camera", {{"width", size.width}, {"height", size.height}, {"fx", k.fx}, {"fy", k.fy},
                  {"cx", k.cx}, {"cy", k.cy}}},
      {"checks", checks},
      {"ok", ok}};
}

}  // namespace arkiosk::app
