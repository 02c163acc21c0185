#include "arkiosk/render/world_view.hpp"

namespace arkiosk::render {

Result<std::unique_ptr<WorldRenderer>> WorldRenderer::create(const Scene& scene) {
  if (scene.real.empty()) return fail(Errc::invalid_argument, "the scene has no real objects to see");
  if (scene.real.size() > 254) return fail(Errc::invalid_argument, "the scene has more than 254 real objects");
  auto c = Compositor::create(scene.intrinsics, scene.size, scene.clip);
  if (!c) return tl::unexpected(c.error());
  std::unique_ptr<WorldRenderer> w(new WorldRenderer);
  w->scene_ = scene;
  w->compositor_ = std::move(*c);
  for (const auto& o : scene.real) w->meshes_.push_back(w->compositor_->add_mesh(o.mesh));
  return w;
}

WorldRenderer::~WorldRenderer() = default;

Result<WorldView> WorldRenderer::render(const Transform& T_world_camera) {
  const Transform T_camera_world = T_world_camera.inverse();
  const ImageSize size = scene_.size;
  const auto pixels = static_cast<std::size_t>(size.width) * static_cast<std::size_t>(size.height);
  // The real objects drawn as the "virtual" layer on black: lit, in their colours.
  Frame f;
  f.mode = OutputMode::luma_key;
  f.occlusion = Occlusion::none;
  for (std::size_t i = 0; i < meshes_.size(); ++i) {
    const SceneObject& o = scene_.real[i];
    f.virtual_objects.push_back({meshes_[i], T_camera_world * o.T_world_object, o.colour, false, o.material});
  }
  if (auto ok = compositor_->render(f); !ok) return tl::unexpected(ok.error());
  WorldView view;
  const std::vector<std::uint8_t> rgba = compositor_->read_rgba();
  view.colour = {size, std::vector<std::uint8_t>(3 * pixels)};
  for (std::size_t p = 0; p < pixels; ++p)
    for (std::size_t ch = 0; ch < 3; ++ch) view.colour.rgb[3 * p + ch] = rgba[4 * p + ch];
  view.depth = {size, compositor_->read_camera_z()};
  // Which object: the same frame unlit, each object in a grey that is its number.
  f.unlit = true;
  for (std::size_t i = 0; i < f.virtual_objects.size(); ++i)
    f.virtual_objects[i].colour = Vec3::Constant(static_cast<double>(i + 1) / 255.0);
  if (auto ok = compositor_->render(f); !ok) return tl::unexpected(ok.error());
  const std::vector<std::uint8_t> ids = compositor_->read_rgba();
  view.object.resize(pixels);
  for (std::size_t p = 0; p < pixels; ++p) view.object[p] = ids[4 * p];
  return view;
}

}  // namespace arkiosk::render
