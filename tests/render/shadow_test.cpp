// The virtual objects' shadows on the real world against a ray cast from the light, on
// an analytic scene: a real wall 2 m in front of the camera, a virtual box floating in
// front of it, a directional light from behind the camera's left shoulder. A wall pixel
// is in shadow when the ray from its surface point towards the light meets the box.
// Pixels within the penumbra of the shadow's edge are left out; of the rest, at least
// 99 % must be dark where the ray cast says shadow and untouched where it says light,
// by model-based occlusion (hard and soft edges) and by the depth map.
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>

#include <gtest/gtest.h>

#include "arkiosk/render/compositor.hpp"
#include "arkiosk/render/video_frame.hpp"
#include "render_truth.hpp"

namespace arkiosk::render {
namespace {

using namespace test;

const Box kWall{{3.0, 3.0, 0.2}, make_transform(Quat::Identity(), Vec3(0, 0, 2.1))};  // its face at z = 2
const Box kFloating{{0.3, 0.25, 0.2}, make_transform(rotation_from_rotvec(Vec3(0.3, 0.5, 0.2)), Vec3(0.05, -0.02, 1.35))};
const Vec3 kToLight = Vec3(-0.5, -0.45, -1.0).normalized();

// Whether the ray o + t d (t > 0) meets the box (slabs in the box's frame).
bool ray_meets(const Box& box, const Vec3& o_cam, const Vec3& d_cam) {
  const Transform inv = box.T_camera_box.inverse();
  const Vec3 o = inv * o_cam, d = inv.linear() * d_cam;
  double t0 = 1e-9, t1 = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    const double h = 0.5 * box.size[a];
    if (std::abs(d[a]) < 1e-15) {
      if (std::abs(o[a]) > h) return false;
      continue;
    }
    double ta = (-h - o[a]) / d[a], tb = (h - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

enum class Truth { object, lit, shadow, penumbra, off_wall };

// What pixel (u, v) should show.
Truth truth_at(const Intrinsics& k, int u, int v, double penumbra_m) {
  const Vec3 d((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
  if (hit(kFloating, k, u, v)) return Truth::object;
  const Vec3 p = d * 2.0;  // on the wall's face
  if (std::abs(p.x()) > 1.4 || std::abs(p.y()) > 1.4) return Truth::off_wall;
  const bool shadow = ray_meets(kFloating, p, kToLight);
  // Around the point in the wall's plane, as far as the soft edge reaches and a pixel more.
  const double r = 0.5 * penumbra_m + 2.0 * 2.0 / k.fx;
  for (int i = 0; i < 16; ++i) {
    const double a = 2 * M_PI * i / 16;
    if (ray_meets(kFloating, p + r * Vec3(std::cos(a), std::sin(a), 0), kToLight) != shadow) return Truth::penumbra;
  }
  return shadow ? Truth::shadow : Truth::lit;
}

struct Case {
  const char* name;
  Occlusion occlusion;
  OcclusionEdge edges;
};

class Shadow : public Render {};

TEST_F(Shadow, FallsWhereTheRayCastFromTheLightSays) {
  const ImageSize size{480, 360};
  const Intrinsics k = camera(size);
  auto c = compositor(size);
  ASSERT_TRUE(c);
  const std::size_t wall = c->add_mesh(make_box(kWall.size)), box = c->add_mesh(make_box(kFloating.size));
  const RgbImage grey{size, std::vector<std::uint8_t>(static_cast<std::size_t>(size.width * size.height) * 3, 200)};
  const DepthMap depth = ray_cast_depth(k, size, kWall);
  Frame f;
  f.video = view_of(grey);
  f.real = {{wall, kWall.T_camera_box}};
  f.virtual_objects = {{box, kFloating.T_camera_box}};
  f.lighting.to_light_camera = kToLight;
  f.shadows.enabled = true;
  f.depth = &depth;
  std::vector<Truth> truth(static_cast<std::size_t>(size.width * size.height));
  std::size_t shadowed = 0;
  for (int v = 0; v < size.height; ++v)
    for (int u = 0; u < size.width; ++u) {
      truth[static_cast<std::size_t>(v * size.width + u)] = truth_at(k, u, v, f.shadows.penumbra_m);
      shadowed += truth[static_cast<std::size_t>(v * size.width + u)] == Truth::shadow;
    }
  ASSERT_GT(shadowed, 3000u) << "the scene should cast a shadow of some size";
  for (const Case& cs : {Case{"model, hard", Occlusion::model, OcclusionEdge::hard},
                         Case{"model, soft", Occlusion::model, OcclusionEdge::soft},
                         Case{"depth map", Occlusion::depth, OcclusionEdge::hard}}) {
    SCOPED_TRACE(cs.name);
    f.occlusion = cs.occlusion;
    f.edges = cs.edges;
    ASSERT_TRUE(c->render(f));
    const auto rgba = c->read_rgba();
    std::size_t compared = 0, agree = 0, dark_in_umbra = 0;
    for (std::size_t i = 0; i < truth.size(); ++i) {
      if (truth[i] != Truth::lit && truth[i] != Truth::shadow) continue;
      const int g = rgba[4 * i + 1];
      const bool dark = g < 150;  // a full shadow halves the 200 grey; lit leaves it
      ++compared;
      agree += dark == (truth[i] == Truth::shadow);
      if (truth[i] == Truth::shadow && std::abs(g - 100) <= 2) ++dark_in_umbra;
    }
    const double fraction = static_cast<double>(agree) / static_cast<double>(compared);
    std::printf("shadow (%s): %zu of %zu pixels off the penumbra agree with the ray cast (%.3f %%); %zu of %zu in the "
                "umbra at the full opacity\n",
                cs.name, agree, compared, 100 * fraction, dark_in_umbra, shadowed);
    EXPECT_GE(fraction, 0.99);
    EXPECT_GE(dark_in_umbra, shadowed * 95 / 100);
  }
}

// A real bar between the box and the wall, across part of the box's shadow: where the
// wall is in the bar's own shadow (the camera's image has it), the box's shadow must not
// darken it a second time; the rest of the box's shadow stays. The bar's shadow falls
// beside the bar as the camera sees it (the light comes from behind the camera).
TEST_F(Shadow, ARealModelBetweenTheObjectAndTheSurfaceTakesItsShadow) {
  const ImageSize size{480, 360};
  const Intrinsics k = camera(size);
  auto c = compositor(size);
  ASSERT_TRUE(c);
  const Box plate{{0.9, 0.06, 0.02}, make_transform(Quat::Identity(), Vec3(0.4, 0.2, 1.8))};
  const RgbImage grey{size, std::vector<std::uint8_t>(static_cast<std::size_t>(size.width * size.height) * 3, 200)};
  Frame f;
  f.video = view_of(grey);
  f.real = {{c->add_mesh(make_box(kWall.size)), kWall.T_camera_box}, {c->add_mesh(make_box(plate.size)), plate.T_camera_box}};
  f.virtual_objects = {{c->add_mesh(make_box(kFloating.size)), kFloating.T_camera_box}};
  f.lighting.to_light_camera = kToLight;
  f.shadows.enabled = true;
  f.occlusion = Occlusion::model;
  ASSERT_TRUE(c->render(f));
  const auto rgba = c->read_rgba();
  std::size_t behind_plate = 0, behind_plate_dark = 0, open = 0, open_dark = 0;
  for (int v = 0; v < size.height; ++v)
    for (int u = 0; u < size.width; ++u) {
      if (hit(plate, k, u, v)) continue;  // the plate itself, not the wall
      const Truth t = truth_at(k, u, v, f.shadows.penumbra_m);
      if (t != Truth::shadow) continue;
      const Vec3 p = Vec3((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0) * 2.0;
      bool under_plate = false;  // the plate's shadow, with the soft edge's reach around it
      for (int i = 0; i <= 16; ++i) {
        const double a = 2 * M_PI * i / 16, r = i == 16 ? 0.0 : 0.5 * f.shadows.penumbra_m + 0.01;
        under_plate |= ray_meets(plate, p + r * Vec3(std::cos(a), std::sin(a), 0), kToLight);
      }
      const bool fully_under = ray_meets(plate, p, kToLight);
      const bool dark = rgba[4 * (static_cast<std::size_t>(v) * size.width + u) + 1] < 150;
      if (fully_under && under_plate) {
        bool all = true;
        for (int i = 0; i < 16; ++i) {
          const double a = 2 * M_PI * i / 16, r = 0.5 * f.shadows.penumbra_m + 0.01;
          all &= ray_meets(plate, p + r * Vec3(std::cos(a), std::sin(a), 0), kToLight);
        }
        if (!all) continue;  // the plate's shadow edge
        ++behind_plate;
        behind_plate_dark += dark;
      } else if (!under_plate) {
        ++open;
        open_dark += dark;
      }
    }
  std::printf("box's shadow behind the bar: %zu of %zu pixels darkened; in the open: %zu of %zu\n", behind_plate_dark,
              behind_plate, open_dark, open);
  EXPECT_GT(behind_plate, 100u);
  EXPECT_GT(open, 300u);
  EXPECT_LE(behind_plate_dark, behind_plate / 100);
  EXPECT_GE(open_dark, open * 99 / 100);
}

TEST_F(Shadow, TheAlphaKeyCarriesItAndTheLumaKeyCannot) {
  const ImageSize size{320, 240};
  const Intrinsics k = camera(size);
  auto c = compositor(size);
  ASSERT_TRUE(c);
  Frame f;
  f.real = {{c->add_mesh(make_box(kWall.size)), kWall.T_camera_box}};
  f.virtual_objects = {{c->add_mesh(make_box(kFloating.size)), kFloating.T_camera_box}};
  f.lighting.to_light_camera = kToLight;
  f.shadows.enabled = true;
  f.shadows.opacity = 0.6;
  f.mode = OutputMode::alpha_key;
  ASSERT_TRUE(c->render(f));
  const auto alpha = c->read_rgba();
  f.mode = OutputMode::luma_key;
  ASSERT_TRUE(c->render(f));
  const auto luma = c->read_rgba();
  std::size_t umbra = 0, keyed = 0, lit = 0, clear = 0;
  for (int v = 0; v < size.height; ++v)
    for (int u = 0; u < size.width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v * size.width + u);
      const Truth t = truth_at(k, u, v, f.shadows.penumbra_m);
      if (t == Truth::shadow) {
        ++umbra;
        // Black at the shadow's opacity over nothing: a mixer darkens its background by it.
        keyed += alpha[4 * i] == 0 && std::abs(alpha[4 * i + 3] - 153) <= 1 && luma[4 * i] == 0 && luma[4 * i + 3] == 0;
      } else if (t == Truth::lit) {
        ++lit;
        clear += alpha[4 * i + 3] == 0;
      }
    }
  EXPECT_GT(umbra, 1000u);
  EXPECT_EQ(keyed, umbra);
  EXPECT_EQ(clear, lit);
}

}  // namespace
}  // namespace arkiosk::render
