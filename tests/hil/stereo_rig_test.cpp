// Stereo depth of the paper's table scene (hil/scenes/table.json) through the emulated
// camera at 1280x720: the left camera at the scene's pose, the right one 12 cm along its
// x, toed in 3 degrees toward it and rolled 1 degree, with slightly different
// intrinsics: an unrectified pair. Rectified stereo depth, on the left camera's own
// pixels, against the left camera's ground-truth depth: how much of the truth it covers
// and how much of that lies within 2 %. The raw pair matched directly must do far
// worse, so the test fails if rectification stops working.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>

#include <gtest/gtest.h>

#include "arkiosk/hil_camera/emulated_camera.hpp"
#include "arkiosk/render/gl_context.hpp"
#include "arkiosk/world/depth_source.hpp"

namespace arkiosk::hil {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// BT.601 luma of a packed RGB frame.
world::GreyImage grey(const camera::CapturedFrame& f) {
  world::GreyImage g{f.image.size, {}};
  g.px.reserve(static_cast<std::size_t>(f.image.size.width * f.image.size.height));
  for (int v = 0; v < f.image.size.height; ++v) {
    const std::uint8_t* row = f.image.planes[0].data + static_cast<std::ptrdiff_t>(v) * f.image.planes[0].stride;
    for (int u = 0; u < f.image.size.width; ++u)
      g.px.push_back(static_cast<std::uint8_t>(
          std::lround(0.299 * row[3 * u] + 0.587 * row[3 * u + 1] + 0.114 * row[3 * u + 2])));
  }
  return g;
}

struct Shot {
  world::GreyImage image;
  DepthMap truth;
};

Result<Shot> shoot(const render::Scene& scene, const Transform& T_world_camera) {
  auto camera = EmulatedCamera::create(scene, 0.0);
  if (!camera) return tl::unexpected(camera.error());
  (*camera)->set_pose(T_world_camera);
  auto frame = (*camera)->next(1'000'000'000);
  if (!frame) return tl::unexpected(frame.error());
  return Shot{grey(*frame), (*camera)->truth().depth};
}

struct Score {
  std::size_t known = 0, given = 0, close = 0;
  double coverage() const { return static_cast<double>(given) / static_cast<double>(known); }
  double within() const { return static_cast<double>(close) / static_cast<double>(known); }
  double within_of_given() const { return static_cast<double>(close) / static_cast<double>(given); }
};

Score score(const DepthMap& got, const DepthMap& truth, double tolerance) {
  Score s;
  for (std::size_t i = 0; i < truth.z_m.size(); ++i) {
    if (!(truth.z_m[i] > 0)) continue;
    ++s.known;
    if (!(got.z_m[i] > 0)) continue;
    ++s.given;
    s.close += std::abs(got.z_m[i] - truth.z_m[i]) <= tolerance * truth.z_m[i];
  }
  return s;
}

class StereoRigTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto gl = render::HeadlessGl::create();
    ASSERT_TRUE(gl) << gl.error().message;
    gl_ = std::move(*gl);
  }
  std::unique_ptr<render::HeadlessGl> gl_;
};

TEST_F(StereoRigTest, RectifiedDepthOfTheTableSceneMatchesTheLeftCamerasTruth) {
  auto scene = render::load_scene(std::filesystem::path(ARKIOSK_SCENES_DIR) / "table.json");
  ASSERT_TRUE(scene) << scene.error().message;
  // The right camera: a copy of the scene's, a little different, and moved.
  render::Scene right_scene = *scene;
  right_scene.intrinsics.fx = 1012;
  right_scene.intrinsics.fy = 1009;
  right_scene.intrinsics.cx = 645.0;
  right_scene.intrinsics.cy = 355.5;
  const Transform T_left_right =
      make_transform(rotation_from_rotvec(Vec3(0, -3.0 * kDeg, 0)) * rotation_from_rotvec(Vec3(0, 0, 1.0 * kDeg)),
                     Vec3(0.12, 0, 0));
  auto left = shoot(*scene, scene->T_world_camera);
  ASSERT_TRUE(left) << left.error().message;
  auto right = shoot(right_scene, scene->T_world_camera * T_left_right);
  ASSERT_TRUE(right) << right.error().message;

  float near = 1e9f, far = 0;
  for (float z : left->truth.z_m)
    if (z > 0) near = std::min(near, z), far = std::max(far, z);
  std::printf("the left camera's truth: Z from %.2f to %.2f m\n", near, far);

  world::StereoRig rig;
  rig.left = scene->intrinsics;
  rig.right = right_scene.intrinsics;
  rig.size = scene->size;
  rig.T_right_left = T_left_right.inverse();
  world::StereoOptions o;
  // The room's 2.4 to 5.8 m at f about 940 px and B 12 cm: disparities of 19 to 47 px.
  // A 7 px block: fewer wrong matches on the far wall than 5, edges still tight.
  o.min_disparity = 16;
  o.max_disparity = 64;
  o.block_size = 7;
  double within_rectified = 0;
  for (const double alpha : {0.0, 1.0}) {
    auto source = world::StereoDepthSource::create(rig, o, world::RectifyOptions{alpha});
    ASSERT_TRUE(source) << source.error().message;
    world::DepthQuery q;
    q.left = &left->image;
    q.right = &right->image;
    const auto t0 = std::chrono::steady_clock::now();
    auto depth = (*source)->depth(q);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    ASSERT_TRUE(depth) << depth.error().message;
    const Score s = score(*depth, left->truth, 0.02);
    std::printf("rectified, alpha %.0f (f %.1f px): coverage %.1f %%, within 2 %% %.1f %% (%.1f %% of those given); %.0f ms\n",
                alpha, (*source)->rectifier().focal_px(), 100 * s.coverage(), 100 * s.within(), 100 * s.within_of_given(),
                ms);
    // Measured with llvmpipe: alpha 1 (the default) covers 89.0 % with 83.1 % within
    // 2 %; alpha 0 crops the left image's border away: 74.2 % and 70.1 %.
    if (alpha == 1.0) {
      EXPECT_GT(s.coverage(), 0.84);
      EXPECT_GT(s.within(), 0.77);
      within_rectified = s.within();
    }
  }

  // The old path: the unrectified pair straight into semi-global matching.
  auto raw = world::stereo_disparity(left->image, right->image, o);
  ASSERT_TRUE(raw) << raw.error().message;
  const Score r = score(world::disparity_to_depth(*raw, rig.left.fx, 0.12), left->truth, 0.02);
  std::printf("unrectified, matched directly: coverage %.1f %%, within 2 %% %.1f %%\n", 100 * r.coverage(),
              100 * r.within());
  EXPECT_LT(r.within(), 0.1);  // measured 0.7 %
  EXPECT_LT(r.within(), 0.2 * within_rectified);
}

}  // namespace
}  // namespace arkiosk::hil
