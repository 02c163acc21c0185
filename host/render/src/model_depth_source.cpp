#include "arkiosk/render/model_depth_source.hpp"

namespace arkiosk::render {

Result<DepthMap> artificial_depth_map(Compositor& compositor, const std::vector<Instance>& real) {
  if (auto ok = compositor.render_depth(real); !ok) return tl::unexpected(ok.error());
  return DepthMap{compositor.size(), compositor.read_camera_z()};
}

Result<std::unique_ptr<ModelDepthSource>> ModelDepthSource::create(const Scene& scene) {
  if (scene.real.empty()) return fail(Errc::invalid_argument, "model depth: the scene has no real objects to draw");
  auto compositor = Compositor::create(scene.intrinsics, scene.size, scene.clip);
  if (!compositor) return fail(compositor.error().code, "model depth: " + compositor.error().message);
  std::unique_ptr<ModelDepthSource> s(new ModelDepthSource);
  s->compositor_ = std::move(*compositor);
  s->size_ = scene.size;
  for (const SceneObject& o : scene.real) {
    s->meshes_.push_back(s->compositor_->add_mesh(o.mesh));
    s->T_world_object_.push_back(o.T_world_object);
  }
  return s;
}

ModelDepthSource::~ModelDepthSource() = default;

Result<DepthMap> ModelDepthSource::depth(const world::DepthQuery& q) {
  if (!q.T_world_camera.matrix().allFinite()) {
    return fail(Errc::invalid_argument, describe() + ": the query's camera pose is not finite");
  }
  const Transform T_camera_world = q.T_world_camera.inverse();
  std::vector<Instance> real;
  real.reserve(meshes_.size());
  for (std::size_t i = 0; i < meshes_.size(); ++i) {
    Instance in;
    in.mesh = meshes_[i];
    in.T_camera_object = T_camera_world * T_world_object_[i];
    real.push_back(in);
  }
  return artificial_depth_map(*compositor_, real);
}

std::string ModelDepthSource::describe() const {
  return "registered models (" + std::to_string(meshes_.size()) + ") drawn at " + std::to_string(size_.width) + "x" +
         std::to_string(size_.height);
}

}  // namespace arkiosk::render
