#include "arkiosk/hil_camera/emulated_camera.hpp"

#include <thread>

#include "arkiosk/render/compositor.hpp"

namespace arkiosk::hil {

struct EmulatedCamera::State {
  render::Scene scene;
  double rate_hz = 0;
  std::unique_ptr<render::Compositor> compositor;
  std::vector<std::size_t> meshes;  // per real object
  Transform T_world_camera = Transform::Identity();
  GroundTruth truth;
  std::uint64_t sequence = 0;
  TimeNs start_ns = 0;
  camera::SourceStatus status;
};

Result<std::unique_ptr<EmulatedCamera>> EmulatedCamera::create(const render::Scene& scene, double rate_hz) {
  if (scene.real.empty()) return fail(Errc::invalid_argument, "emulated camera: the scene has no real objects to see");
  if (scene.real.size() > 254) return fail(Errc::invalid_argument, "emulated camera: at most 254 real objects");
  if (!(rate_hz >= 0.0)) return fail(Errc::invalid_argument, "emulated camera: the rate must be 0 or more");
  auto c = render::Compositor::create(scene.intrinsics, scene.size, scene.clip);
  if (!c) return tl::unexpected(c.error());
  std::unique_ptr<EmulatedCamera> camera(new EmulatedCamera);
  camera->state_ = std::make_unique<State>();
  State& s = *camera->state_;
  s.scene = scene;
  s.rate_hz = rate_hz;
  s.compositor = std::move(*c);
  for (const auto& o : scene.real) s.meshes.push_back(s.compositor->add_mesh(o.mesh));
  s.T_world_camera = scene.T_world_camera;
  s.start_ns = monotonic_ns();
  s.status.state = "running";
  return camera;
}

EmulatedCamera::~EmulatedCamera() = default;

void EmulatedCamera::set_pose(const Transform& T_world_camera) { state_->T_world_camera = T_world_camera; }

Result<camera::CapturedFrame> EmulatedCamera::next(TimeNs timeout_ns) {
  State& s = *state_;
  if (s.rate_hz > 0) {
    const TimeNs due = s.start_ns + s_to_ns(static_cast<double>(s.sequence) / s.rate_hz);
    const TimeNs now = monotonic_ns();
    if (due - now > timeout_ns) {
      std::this_thread::sleep_for(std::chrono::nanoseconds(timeout_ns));
      return fail(Errc::timeout, describe() + ": the next frame is not due yet");
    }
    if (due > now) std::this_thread::sleep_for(std::chrono::nanoseconds(due - now));
  }
  const Transform T_camera_world = s.T_world_camera.inverse();
  const auto size = s.scene.size;
  const auto pixels = static_cast<std::size_t>(size.width) * static_cast<std::size_t>(size.height);
  // The real world as the camera sees it: lit, on black, each object in its colour.
  render::Frame f;
  f.mode = render::OutputMode::luma_key;
  f.occlusion = render::Occlusion::none;
  for (std::size_t i = 0; i < s.meshes.size(); ++i)
    f.virtual_objects.push_back({s.meshes[i], T_camera_world * s.scene.real[i].T_world_object, s.scene.real[i].colour});
  if (auto ok = s.compositor->render(f); !ok) return tl::unexpected(ok.error());
  const std::vector<std::uint8_t> rgba = s.compositor->read_rgba();
  s.truth.depth = {size, s.compositor->read_camera_z()};
  // Which object: the same frame unlit, each object in a colour that is its number.
  f.unlit = true;
  for (std::size_t i = 0; i < f.virtual_objects.size(); ++i)
    f.virtual_objects[i].colour = Vec3::Constant(static_cast<double>(i + 1) / 255.0);
  if (auto ok = s.compositor->render(f); !ok) return tl::unexpected(ok.error());
  const std::vector<std::uint8_t> ids = s.compositor->read_rgba();
  s.truth.object.resize(pixels);
  for (std::size_t p = 0; p < pixels; ++p) s.truth.object[p] = ids[4 * p];

  auto rgb = std::make_shared<std::vector<std::uint8_t>>(3 * pixels);
  for (std::size_t p = 0; p < pixels; ++p)
    for (int ch = 0; ch < 3; ++ch) (*rgb)[3 * p + static_cast<std::size_t>(ch)] = rgba[4 * p + static_cast<std::size_t>(ch)];
  camera::CapturedFrame out;
  out.image.format = PixelFormat::rgb24;
  out.image.size = size;
  out.image.planes[0] = {rgb->data(), 3 * size.width};
  out.t_ns = monotonic_ns();
  out.sequence = s.sequence++;
  out.buffer = std::move(rgb);
  ++s.status.frames;
  return out;
}

ImageSize EmulatedCamera::size() const { return state_->scene.size; }
std::string EmulatedCamera::describe() const {
  return "emulated camera " + std::to_string(state_->scene.size.width) + "x" +
         std::to_string(state_->scene.size.height) + " over " + std::to_string(state_->scene.real.size()) +
         " real object(s)";
}
camera::SourceStatus EmulatedCamera::status() const { return state_->status; }
const GroundTruth& EmulatedCamera::truth() const { return state_->truth; }

}  // namespace arkiosk::hil
