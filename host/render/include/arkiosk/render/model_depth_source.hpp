#pragma once
// Depth from the registered models: the paper's artificial depth map (section 4.2). The
// real objects are drawn into the depth buffer alone and read back as camera Z.
#include <memory>
#include <string>
#include <vector>

#include "arkiosk/core/depth.hpp"
#include "arkiosk/core/error.hpp"
#include "arkiosk/render/compositor.hpp"
#include "arkiosk/render/scene.hpp"
#include "arkiosk/world/depth_source.hpp"

namespace arkiosk::render {

// Renders `real` objects (in the camera frame) depth-only with `compositor`. Pixels no
// object covers have no data (0).
Result<DepthMap> artificial_depth_map(Compositor& compositor, const std::vector<Instance>& real);

// The registered models seen from each query's T_world_camera. Needs a current GL
// context for its whole life (it keeps its own compositor at the scene's camera) and
// must be called from that context's thread.
class ModelDepthSource final : public world::DepthSource {
 public:
  // Fails when the scene has no real objects or its camera is invalid.
  static Result<std::unique_ptr<ModelDepthSource>> create(const Scene& scene);
  ~ModelDepthSource() override;
  Result<DepthMap> depth(const world::DepthQuery& query) override;
  std::string describe() const override;

 private:
  ModelDepthSource() = default;
  std::unique_ptr<Compositor> compositor_;
  std::vector<Transform> T_world_object_;  // per mesh in the compositor, in order
  std::vector<std::size_t> meshes_;
  ImageSize size_;
};

}  // namespace arkiosk::render
