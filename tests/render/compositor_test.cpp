// The compositor on a real GLES 3 rasteriser (Mesa llvmpipe, EGL surfaceless) against
// ground truth computed on the CPU: boxes and planes at known poses, ray-cast through
// every pixel centre with Eq. 1. Checks both occlusion modes, that no-data depth never
// occludes, the depth read-back, and the output modes.
#include "arkiosk/render/compositor.hpp"

#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "render_truth.hpp"

namespace arkiosk::render {
namespace {

using namespace test;

Frame luma_frame(std::size_t box_mesh, std::size_t virtual_mesh) {
  Frame f;
  f.mode = OutputMode::luma_key;
  f.unlit = true;
  f.real = {{box_mesh, kReal.T_camera_box, Vec3::Ones()}};
  f.virtual_objects = {{virtual_mesh, kVirtual.T_camera_box, Vec3::Ones()}};
  return f;
}

TEST_F(Render, ModelBasedOcclusionMatchesTheRayCastTruth) {
  const ImageSize size{640, 480};
  auto c = compositor(size);
  ASSERT_TRUE(c);
  const std::size_t real = c->add_mesh(make_box(kReal.size));
  const std::size_t virt = c->add_mesh(make_box(kVirtual.size));
  Frame f = luma_frame(real, virt);
  f.occlusion = Occlusion::model;
  ASSERT_TRUE(c->render(f));
  const auto truth = truth_mask(camera(size), size, {kReal});
  const Agreement a = compare(truth, rendered_mask(c->read_rgba()), size);
  std::printf("model-based: %zu of %zu pixels agree (%.4f %%), %zu visible\n", a.agree, a.compared,
              100 * a.fraction(), a.visible);
  EXPECT_GE(a.fraction(), 0.999);
  EXPECT_GT(a.visible, 5000u);  // the virtual box shows ...
  const auto unoccluded = truth_mask(camera(size), size, {});
  EXPECT_LT(a.visible, compare(unoccluded, unoccluded, size).visible);  // ... and is partly hidden
}

TEST_F(Render, DepthBasedOcclusionMatchesTheRayCastTruth) {
  const ImageSize size{640, 480};
  auto c = compositor(size);
  ASSERT_TRUE(c);
  const std::size_t real = c->add_mesh(make_box(kReal.size));
  const std::size_t virt = c->add_mesh(make_box(kVirtual.size));
  const DepthMap depth = ray_cast_depth(camera(size), size, kReal);
  Frame f = luma_frame(real, virt);
  f.occlusion = Occlusion::depth;
  f.depth = &depth;
  ASSERT_TRUE(c->render(f));
  const Agreement a = compare(truth_mask(camera(size), size, {kReal}), rendered_mask(c->read_rgba()), size);
  std::printf("depth-based: %zu of %zu pixels agree (%.4f %%)\n", a.agree, a.compared, 100 * a.fraction());
  EXPECT_GE(a.fraction(), 0.999);
}

TEST_F(Render, PixelsWithoutDepthDataNeverOcclude) {
  const ImageSize size{640, 480};
  auto c = compositor(size);
  ASSERT_TRUE(c);
  const std::size_t virt = c->add_mesh(make_box(kVirtual.size));
  // A real wall at 1.5 m, in front of the whole virtual box, except two holes without
  // data: zeros on the left, NaNs on the right.
  DepthMap depth{size, std::vector<float>(static_cast<std::size_t>(size.width * size.height), 1.5f)};
  for (int v = 150; v < 330; ++v)
    for (int u = 0; u < size.width; ++u) {
      float& z = depth.z_m[static_cast<std::size_t>(v * size.width + u)];
      if (u >= 300 && u < 360) z = 0.0f;
      if (u >= 360 && u < 420) z = std::numeric_limits<float>::quiet_NaN();
    }
  Frame f;
  f.mode = OutputMode::luma_key;
  f.unlit = true;
  f.occlusion = Occlusion::depth;
  f.depth = &depth;
  f.virtual_objects = {{virt, kVirtual.T_camera_box, Vec3::Ones()}};
  ASSERT_TRUE(c->render(f));
  const auto got = rendered_mask(c->read_rgba());
  std::vector<bool> truth(got.size());
  std::size_t in_holes = 0;
  for (int v = 0; v < size.height; ++v)
    for (int u = 0; u < size.width; ++u) {
      const bool hole = v >= 150 && v < 330 && u >= 300 && u < 420;
      const bool shown = hole && hit(kVirtual, camera(size), u, v).has_value();
      truth[static_cast<std::size_t>(v * size.width + u)] = shown;
      in_holes += shown;
    }
  ASSERT_GT(in_holes, 1000u);  // the holes do cross the virtual box
  const Agreement a = compare(truth, got, size);
  std::printf("no-data holes: %zu of %zu pixels agree\n", a.agree, a.compared);
  EXPECT_EQ(a.agree, a.compared);
}

// A tilted plane (a thin, wide box) around 2 m: every pixel's Z read back from the
// depth buffer against the plane's analytic Z.
void expect_depth_round_trip(Compositor& c, ImageSize size) {
  const Box plane{{6.0, 6.0, 0.001}, make_transform(rotation_from_rotvec(Vec3(0.3, -0.25, 0.0)), Vec3(0.0, 0.0, 2.0))};
  const std::size_t mesh = c.add_mesh(make_box(plane.size));
  Frame f;
  f.mode = OutputMode::luma_key;
  f.occlusion = Occlusion::none;
  f.virtual_objects = {{mesh, plane.T_camera_box, Vec3::Ones()}};
  ASSERT_TRUE(c.render(f));
  const auto z = c.read_camera_z();
  double worst = 0;
  std::size_t compared = 0;
  for (int v = 0; v < size.height; ++v)
    for (int u = 0; u < size.width; ++u) {
      const auto truth = hit(plane, camera(size), u, v);
      if (!truth) continue;
      const double dz = std::abs(z[static_cast<std::size_t>(v * size.width + u)] - *truth);
      worst = std::max(worst, dz);
      ++compared;
    }
  std::printf("%dx%d: worst depth read-back error %.4f mm over %zu pixels (plane at about 2 m)\n",
              size.width, size.height, 1e3 * worst, compared);
  EXPECT_EQ(compared, static_cast<std::size_t>(size.width * size.height));
  EXPECT_LT(worst, 0.001);
}

TEST_F(Render, DepthReadBackIsWithinAMillimetreAt2m) {
  for (const ImageSize size : {ImageSize{640, 480}, ImageSize{1280, 720}}) {
    auto c = compositor(size);
    ASSERT_TRUE(c);
    expect_depth_round_trip(*c, size);
  }
}

TEST_F(Render, LumaKeyIsBlackWhereNothingVirtualShowsAndAgreesWithTheComposite) {
  const ImageSize size{320, 240};
  auto c = compositor(size);
  ASSERT_TRUE(c);
  const std::size_t real = c->add_mesh(make_box(kReal.size));
  const std::size_t virt = c->add_mesh(make_box(kVirtual.size));
  RgbImage video{size, std::vector<std::uint8_t>(static_cast<std::size_t>(3 * size.width * size.height))};
  std::mt19937 rng(1);
  for (auto& b : video.rgb) b = static_cast<std::uint8_t>(rng() % 256);
  Frame f;
  f.occlusion = Occlusion::model;
  f.video = view_of(video);
  f.real = {{real, kReal.T_camera_box}};
  f.virtual_objects = {{virt, kVirtual.T_camera_box, Vec3(0.9, 0.5, 0.2)}};
  f.mode = OutputMode::luma_key;
  ASSERT_TRUE(c->render(f));
  const auto luma = c->read_rgba();
  f.mode = OutputMode::composite;
  ASSERT_TRUE(c->render(f));
  const auto composite = c->read_rgba();
  f.mode = OutputMode::alpha_key;
  ASSERT_TRUE(c->render(f));
  const auto alpha = c->read_rgba();
  const auto truth = truth_mask(camera(size), size, {kReal});
  std::size_t black = 0, virtual_pixels = 0;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const bool shows = alpha[4 * i + 3] == 255;
    EXPECT_TRUE(alpha[4 * i + 3] == 0 || shows);
    if (!shows) {
      // Nothing virtual: the keyer's input is exactly black, the composite is the video.
      EXPECT_EQ(luma[4 * i] | luma[4 * i + 1] | luma[4 * i + 2], 0) << i;
      for (int ch = 0; ch < 3; ++ch) EXPECT_EQ(composite[4 * i + ch], video.rgb[3 * i + ch]) << i;
      for (int ch = 0; ch < 3; ++ch) EXPECT_EQ(alpha[4 * i + ch], 0) << i;  // premultiplied
      ++black;
    } else {
      for (int ch = 0; ch < 3; ++ch) EXPECT_EQ(composite[4 * i + ch], luma[4 * i + ch]) << i;
      ++virtual_pixels;
    }
  }
  std::printf("%zu virtual pixels, %zu black\n", virtual_pixels, black);
  EXPECT_GT(virtual_pixels, 1000u);
}

TEST_F(Render, AFrameThatDoesNotFitIsRefused) {
  auto c = compositor({64, 48});
  ASSERT_TRUE(c);
  Frame f;
  f.occlusion = Occlusion::depth;
  auto r = c->render(f);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("needs a depth map"), std::string::npos);
  f.occlusion = Occlusion::none;
  f.virtual_objects = {{7, Transform::Identity()}};
  r = c->render(f);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("mesh 7"), std::string::npos);
}

}  // namespace
}  // namespace arkiosk::render
