// The registered models as a world::DepthSource: a box placed in the world and seen from
// two camera poses, its depth map against the analytic ray cast of the same box (within
// 1 mm away from its outline, no data off it).
#include "arkiosk/render/model_depth_source.hpp"

#include <cmath>

#include <gtest/gtest.h>

#include "render_truth.hpp"

namespace arkiosk::render {
namespace {

using namespace test;

struct Compared {
  std::size_t on_box = 0, off_box = 0, wrong_off = 0;
  double worst = 0;
};

// Pixels next to the box's outline are skipped: there raster and ray cast may differ.
Compared compare_with_truth(const DepthMap& got, const DepthMap& truth) {
  Compared c;
  const int w = truth.size.width;
  for (int v = 1; v + 1 < truth.size.height; ++v)
    for (int u = 1; u + 1 < w; ++u) {
      const auto i = static_cast<std::size_t>(v * w + u);
      const bool on = truth.z_m[i] > 0;
      bool edge = false;
      for (int dv = -1; dv <= 1; ++dv)
        for (int du = -1; du <= 1; ++du) edge |= (truth.z_m[static_cast<std::size_t>((v + dv) * w + u + du)] > 0) != on;
      if (edge) continue;
      if (on) {
        ++c.on_box;
        c.worst = std::max(c.worst, static_cast<double>(std::abs(got.z_m[i] - truth.z_m[i])));
      } else {
        ++c.off_box;
        c.wrong_off += got.z_m[i] > 0;
      }
    }
  return c;
}

TEST_F(Render, TheModelsDepthMatchesARayCastFromEachQueriedPose) {
  const ImageSize size{640, 480};
  const Transform T_world_camera = make_transform(rotation_from_rotvec(Vec3(-1.9, 0.2, 0.1)), Vec3(0.4, -2.0, 1.5));
  Scene scene;
  scene.intrinsics = camera(size);
  scene.size = size;
  scene.clip = kClip;
  scene.real.push_back({"box", make_box(kReal.size), T_world_camera * kReal.T_camera_box, Vec3::Ones(), Material::plain, std::nullopt, {}});
  auto source = ModelDepthSource::create(scene);
  ASSERT_TRUE(source) << source.error().message;
  const Transform moved = T_world_camera * make_transform(rotation_from_rotvec(Vec3(0.05, -0.12, 0.0)), Vec3(0.15, 0.0, -0.3));
  for (const Transform& pose : {T_world_camera, moved}) {
    world::DepthQuery q;
    q.T_world_camera = pose;
    auto got = (*source)->depth(q);
    ASSERT_TRUE(got) << got.error().message;
    ASSERT_EQ(got->z_m.size(), static_cast<std::size_t>(size.width * size.height));
    const Box seen{kReal.size, pose.inverse() * scene.real[0].T_world_object};
    const Compared c = compare_with_truth(*got, ray_cast_depth(scene.intrinsics, size, seen));
    std::printf("%s: %zu box pixels, worst %.4f mm; %zu off the box, %zu with data\n", (*source)->describe().c_str(),
                c.on_box, 1e3 * c.worst, c.off_box, c.wrong_off);
    EXPECT_GT(c.on_box, 10000u);
    EXPECT_GT(c.off_box, 10000u);
    EXPECT_LT(c.worst, 0.001);
    EXPECT_EQ(c.wrong_off, 0u);
  }
}

TEST_F(Render, AModelSourceNeedsRealObjectsAndAFinitePose) {
  Scene scene;
  scene.intrinsics = camera({64, 48});
  scene.size = {64, 48};
  auto none = ModelDepthSource::create(scene);
  ASSERT_FALSE(none);
  EXPECT_NE(none.error().message.find("no real objects"), std::string::npos);
  scene.real.push_back({"box", make_box(Vec3(0.2, 0.2, 0.2)), Transform::Identity(), Vec3::Ones(), Material::plain, std::nullopt, {}});
  auto source = ModelDepthSource::create(scene);
  ASSERT_TRUE(source) << source.error().message;
  world::DepthQuery q;
  q.T_world_camera.translation().x() = std::nan("");
  auto d = (*source)->depth(q);
  ASSERT_FALSE(d);
  EXPECT_NE(d.error().message.find("not finite"), std::string::npos);
}

}  // namespace
}  // namespace arkiosk::render
