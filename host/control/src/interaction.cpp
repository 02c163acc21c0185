// The pointer moving one virtual object through the real-time loop, and the drop of the
// others on a thread of their own (control/control.hpp).
#include <fmt/format.h>

#include "arkiosk/control/control.hpp"

namespace arkiosk::control {

Result<std::unique_ptr<Interaction>> start_interaction(const render::Scene& scene, const DepthMap& depth,
                                                       const render::SceneObject& object, const ManipulationSetup& setup,
                                                       physics::PointSet::Kind points, const Vec3& gravity_screen) {
  auto out = std::make_unique<Interaction>();
  auto collider = physics::DepthCollider::create(scene.intrinsics, depth);
  if (!collider) return tl::unexpected(collider.error());
  out->collider = std::make_unique<physics::DepthCollider>(std::move(*collider));
  auto set = point_set_of(object.mesh, points);
  if (!set) return tl::unexpected(set.error());
  out->points = std::make_unique<physics::PointSet>(std::move(*set));
  auto m = Manipulator::create(*out->collider, *out->points, setup, object.T_world_object);
  if (!m) return tl::unexpected(m.error());
  auto world = physics::DepthWorld::create(*out->collider, *out->points, setup.collision);
  if (!world) return tl::unexpected(world.error());
  out->world = std::make_unique<physics::DepthWorld>(std::move(*world));
  auto bounds = physics::bounds_of(vertices_of(object.mesh));
  if (!bounds) return tl::unexpected(bounds.error());
  LoopOptions options;
  options.gravity.gravity_screen = out->gravity_screen = gravity_screen;
  auto loop = RealtimeLoop::start(*m, out->world.get(), {*bounds, centroid_of(object.mesh)}, options);
  if (!loop) return tl::unexpected(loop.error());
  out->loop = std::move(*loop);
  return out;
}

DropJob::DropJob(render::Scene scene, std::optional<DepthMap> depth, DropRequest request,
                 std::vector<std::size_t> objects, std::vector<Transform> starts)
    : thread_([this, scene = std::move(scene), depth = std::move(depth), request, objects = std::move(objects),
               starts = std::move(starts)]() mutable { run(std::move(scene), std::move(depth), request, objects, starts); }) {}

DropJob::~DropJob() {
  cancel_ = true;
  thread_.join();
}

void DropJob::run(render::Scene scene, std::optional<DepthMap> depth, DropRequest request,
                  std::vector<std::size_t> objects, std::vector<Transform> starts) {
  if (!depth) {
    auto rendered = scene_depth_map(scene, std::nullopt);
    if (!rendered) {
      const std::lock_guard lock(mutex_);
      lines_.push_back("no depth map of the world as it is now: " + rendered.error().message);
      done_ = true;
      return;
    }
    depth = std::move(*rendered);
  }
  for (std::size_t k = 0; k < objects.size() && !cancel_; ++k) {
    request.object = scene.virtual_objects[objects[k]].name;
    request.T_world_start = starts[k];
    auto o = drop_object(scene, request, &*depth);
    const std::lock_guard lock(mutex_);
    if (o) {
      rests_.emplace_back(objects[k], o->T_world_rest);
      results_[request.object] = drop_json(*o, request);
      lines_.push_back(fmt::format("{}: {} after {} steps", request.object, physics::to_string(o->result.stop),
                                   o->result.steps));
    } else {
      lines_.push_back(fmt::format("{}: {}", request.object, o.error().message));
    }
  }
  done_ = true;
}

std::vector<std::pair<std::size_t, Transform>> DropJob::rests() const {
  const std::lock_guard lock(mutex_);
  return rests_;
}
std::vector<std::string> DropJob::lines() const {
  const std::lock_guard lock(mutex_);
  return lines_;
}
nlohmann::json DropJob::results() const {
  const std::lock_guard lock(mutex_);
  return results_;
}

}  // namespace arkiosk::control
