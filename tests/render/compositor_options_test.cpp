// The compositor's options on llvmpipe against CPU ground truth: soft occlusion edges
// (the ramp formula of field-references.md, tap by tap), the depth view, the wireframe
// of real models and the bounds of virtual ones (Fig. 4.1: lines on the projected
// edges), back-face culling of closed meshes only, and that writing the real world's
// depth only under the virtual objects changes no pixel of the picture; a pose moved
// just before the virtual pass is drawn as if it had been given from the start.
#include <array>
#include <cmath>

#include "render_truth.hpp"

namespace arkiosk::render {
namespace {

using namespace test;

const ImageSize kSize{480, 360};

std::uint8_t at(const std::vector<std::uint8_t>& rgba, int u, int v, int channel) {
  return rgba[4 * static_cast<std::size_t>(v * kSize.width + u) + static_cast<std::size_t>(channel)];
}

// --- soft edges --------------------------------------------------------------------

// What lit.frag computes, on the CPU: the pixel itself (weight 1/2) and four neighbours
// (1/8 each), each the real Z of the pixel it falls in against the fragment's own Z,
// through the ramp.
double predicted_visibility(const Intrinsics& k, const Box& real, const Box& virtual_plane, const SoftEdges& soft,
                            int u, int v) {
  const double z_virtual = *hit(virtual_plane, k, u, v);
  const double ramp = std::max(soft.ramp_fraction * z_virtual, soft.min_ramp_m);
  const std::array<Vec2, 5> taps = {Vec2(0, 0), Vec2(1, 0), Vec2(-1, 0), Vec2(0, 1), Vec2(0, -1)};
  const std::array<double, 5> weight = {0.5, 0.125, 0.125, 0.125, 0.125};
  double sum = 0;
  for (std::size_t i = 0; i < taps.size(); ++i) {
    const Vec2& t = taps[i];
    // Window offsets are y-up; image rows run down.
    const int col = std::clamp(static_cast<int>(std::floor(u + 0.5 + soft.radius_px * t.x())), 0, kSize.width - 1);
    const int row = std::clamp(static_cast<int>(std::floor(v + 0.5 - soft.radius_px * t.y())), 0, kSize.height - 1);
    const auto z_real = hit(real, k, col, row);
    sum += weight[i] * (z_real ? std::clamp(0.5 + (*z_real - z_virtual) / ramp, 0.0, 1.0) : 1.0);
  }
  return sum;
}

TEST_F(Render, SoftEdgesFollowTheDepthRampTapByTap) {
  // A real plane at 2 m turned about 1 degree, so that its Z crosses the virtual plane's
  // slowly: the blend spans many pixels where a hard test flips. It is turned about both
  // axes, so a map sampled upside down or mirrored would show.
  const Box real{{8.0, 8.0, 0.001}, make_transform(rotation_from_rotvec(Vec3(0.012, 0.016, 0.0)), Vec3(0.0, 0.0, 2.0))};
  const Box plane{{8.0, 8.0, 0.001}, make_transform(Quat::Identity(), Vec3(0.0, 0.0, 2.0))};
  const Intrinsics k = camera(kSize);
  const DepthMap depth = ray_cast_depth(k, kSize, real);
  for (const Occlusion mode : {Occlusion::depth, Occlusion::model}) {
    auto c = compositor(kSize);
    ASSERT_TRUE(c);
    const std::size_t real_mesh = c->add_mesh(make_box(real.size));
    const std::size_t plane_mesh = c->add_mesh(make_box(plane.size));
    Frame f;
    f.mode = OutputMode::luma_key;
    f.unlit = true;
    f.occlusion = mode;
    f.edges = OcclusionEdge::soft;
    f.depth = &depth;
    f.real = {{real_mesh, real.T_camera_box}};
    f.virtual_objects = {{plane_mesh, plane.T_camera_box, Vec3::Ones()}};
    ASSERT_TRUE(c->render(f));
    const auto rgba = c->read_rgba();
    double worst = 0;
    std::size_t partial = 0;
    for (int v = 0; v < kSize.height; ++v)
      for (int u = 0; u < kSize.width; ++u) {
        const double expected = 255.0 * predicted_visibility(k, real, plane, f.soft, u, v);
        worst = std::max(worst, std::abs(at(rgba, u, v, 0) - expected));
        partial += expected > 5 && expected < 250;
      }
    std::printf("%s soft edges: worst %.2f of 255 against the ramp formula; %zu pixels blended\n",
                mode == Occlusion::depth ? "depth-based" : "model-based", worst, partial);
    EXPECT_LT(worst, 2.0);  // 8-bit output, float Z
    EXPECT_GT(partial, static_cast<std::size_t>(kSize.width * kSize.height / 4));
  }
}

TEST_F(Render, SoftEdgesAgreeWithTheHardTestAwayFromTheEdges) {
  const Intrinsics k = camera(kSize);
  const DepthMap depth = ray_cast_depth(k, kSize, kReal);
  const auto truth = truth_mask(k, kSize, {kReal});
  for (const Occlusion mode : {Occlusion::depth, Occlusion::model}) {
    auto c = compositor(kSize);
    ASSERT_TRUE(c);
    Frame f;
    f.mode = OutputMode::luma_key;
    f.unlit = true;
    f.occlusion = mode;
    f.edges = OcclusionEdge::soft;
    f.depth = &depth;
    f.real = {{c->add_mesh(make_box(kReal.size)), kReal.T_camera_box}};
    f.virtual_objects = {{c->add_mesh(make_box(kVirtual.size)), kVirtual.T_camera_box, Vec3::Ones()}};
    ASSERT_TRUE(c->render(f));
    const auto rgba = c->read_rgba();
    std::size_t compared = 0, agree = 0, blended = 0, blended_near_edge = 0;
    for (int v = 3; v + 3 < kSize.height; ++v)
      for (int u = 3; u + 3 < kSize.width; ++u) {
        const bool t = truth[static_cast<std::size_t>(v * kSize.width + u)];
        bool near_edge = false;  // within 2 px: the taps reach 1.1 px, the raster 0.5 more
        for (int dv = -2; dv <= 2; ++dv)
          for (int du = -2; du <= 2; ++du)
            near_edge |= truth[static_cast<std::size_t>((v + dv) * kSize.width + u + du)] != t;
        const int value = at(rgba, u, v, 0);
        if (value > 0 && value < 255) {
          ++blended;
          blended_near_edge += near_edge;
        }
        if (near_edge) continue;
        ++compared;
        agree += (value > 127) == t;
      }
    std::printf("soft, %s: %zu of %zu pixels agree with the hard truth; %zu blended, %zu of them at an edge\n",
                mode == Occlusion::depth ? "depth" : "model", agree, compared, blended, blended_near_edge);
    EXPECT_GE(static_cast<double>(agree), 0.999 * static_cast<double>(compared));
    EXPECT_GT(blended, 100u);  // the edges are soft ...
    EXPECT_GE(static_cast<double>(blended_near_edge), 0.99 * static_cast<double>(blended));  // ... only there
  }
}

// --- the depth view ------------------------------------------------------------------

TEST_F(Render, TheDepthViewShowsTheNearestSurfaceAsGrey) {
  const Intrinsics k = camera(kSize);
  const DepthMap depth = ray_cast_depth(k, kSize, kReal);  // no data off the real box
  auto c = compositor(kSize);
  ASSERT_TRUE(c);
  Frame f;
  f.mode = OutputMode::depth_view;
  f.occlusion = Occlusion::depth;
  f.depth = &depth;
  f.depth_view_far_m = 3.0;
  f.virtual_objects = {{c->add_mesh(make_box(kVirtual.size)), kVirtual.T_camera_box, Vec3::Ones()}};
  ASSERT_TRUE(c->render(f));
  const auto rgba = c->read_rgba();
  double worst = 0;
  std::size_t surfaces = 0, empty = 0, empty_black = 0;
  for (int v = 1; v + 1 < kSize.height; ++v)
    for (int u = 1; u + 1 < kSize.width; ++u) {
      // Skip pixels beside a silhouette, where the raster and the ray cast may differ.
      bool edge = false;
      const bool here = hit(kReal, k, u, v) || hit(kVirtual, k, u, v);
      for (int dv = -1; dv <= 1; ++dv)
        for (int du = -1; du <= 1; ++du)
          edge |= (hit(kReal, k, u + du, v + dv) || hit(kVirtual, k, u + du, v + dv)) != here;
      if (edge) continue;
      if (!here) {
        ++empty;
        empty_black += at(rgba, u, v, 0) == 0 && at(rgba, u, v, 1) == 0 && at(rgba, u, v, 2) == 0;
        continue;
      }
      const double z = std::min(hit(kReal, k, u, v).value_or(1e9), hit(kVirtual, k, u, v).value_or(1e9));
      worst = std::max(worst, std::abs(at(rgba, u, v, 1) - 255.0 * std::clamp(1.0 - z / 3.0, 0.0, 1.0)));
      ++surfaces;
    }
  std::printf("depth view: %zu surface pixels, worst grey error %.2f; %zu of %zu empty pixels black\n", surfaces,
              worst, empty_black, empty);
  EXPECT_GT(surfaces, 5000u);
  EXPECT_LT(worst, 1.5);
  EXPECT_EQ(empty_black, empty);
}

// --- overlays --------------------------------------------------------------------------

struct Segment {
  Vec2 a, b;
};

double distance(const Vec2& p, const Segment& s) {
  const Vec2 d = s.b - s.a;
  const double t = std::clamp((p - s.a).dot(d) / d.squaredNorm(), 0.0, 1.0);
  return (p - (s.a + t * d)).norm();
}

// The 12 edges of a box of `size` at `T_camera_box`, projected with Eq. 1.
std::vector<Segment> projected_box_edges(const Intrinsics& k, const Vec3& size, const Transform& T_camera_box) {
  const auto model = CameraModel::create(k, kSize);
  std::vector<Segment> edges;
  for (int c = 0; c < 8; ++c)
    for (int bit : {1, 2, 4}) {
      if (c & bit) continue;
      auto corner = [&](int i) {
        const Vec3 p(((i & 1) ? 0.5 : -0.5) * size.x(), ((i & 2) ? 0.5 : -0.5) * size.y(),
                     ((i & 4) ? 0.5 : -0.5) * size.z());
        return *model->project(T_camera_box * p);
      };
      edges.push_back({corner(c), corner(c | bit)});
    }
  return edges;
}

// Every line pixel lies within a pixel of an edge, and every edge is drawn.
void expect_lines_on(const std::vector<Segment>& edges, const std::vector<bool>& line, const char* what) {
  std::size_t pixels = 0, off = 0, samples = 0, covered = 0;
  for (int v = 0; v < kSize.height; ++v)
    for (int u = 0; u < kSize.width; ++u) {
      if (!line[static_cast<std::size_t>(v * kSize.width + u)]) continue;
      ++pixels;
      double nearest = 1e9;
      for (const Segment& s : edges) nearest = std::min(nearest, distance(Vec2(u, v), s));
      off += nearest > 1.0;
    }
  for (const Segment& s : edges)
    for (int i = 1; i < 100; ++i) {
      const Vec2 p = s.a + (s.b - s.a) * (i / 100.0);
      const int u = static_cast<int>(std::lround(p.x())), v = static_cast<int>(std::lround(p.y()));
      if (u < 1 || v < 1 || u + 1 >= kSize.width || v + 1 >= kSize.height) continue;
      ++samples;
      bool found = false;
      for (int dv = -1; dv <= 1; ++dv)
        for (int du = -1; du <= 1; ++du) found |= line[static_cast<std::size_t>((v + dv) * kSize.width + u + du)];
      covered += found;
    }
  std::printf("%s: %zu line pixels, %zu more than 1 px off an edge; %zu of %zu edge samples drawn\n", what, pixels,
              off, covered, samples);
  EXPECT_GT(pixels, 300u);
  EXPECT_EQ(off, 0u);
  EXPECT_GE(static_cast<double>(covered), 0.99 * static_cast<double>(samples));
}

TEST_F(Render, TheWireframeOfARealModelLiesOnItsProjectedEdges) {
  auto c = compositor(kSize);
  ASSERT_TRUE(c);
  Frame f;
  f.mode = OutputMode::composite;
  f.occlusion = Occlusion::model;
  f.wireframe_real = true;
  f.wireframe_colour = Vec3(0.0, 1.0, 0.0);
  f.real = {{c->add_mesh(make_box(kReal.size)), kReal.T_camera_box}};
  ASSERT_TRUE(c->render(f));
  const auto rgba = c->read_rgba();
  std::vector<bool> line(static_cast<std::size_t>(kSize.width * kSize.height));
  for (std::size_t i = 0; i < line.size(); ++i) line[i] = rgba[4 * i + 1] > 127;
  expect_lines_on(projected_box_edges(camera(kSize), kReal.size, kReal.T_camera_box), line, "wireframe");
}

TEST_F(Render, AVirtualObjectsBoundsAreDrawnWhenAsked) {
  auto c = compositor(kSize);
  ASSERT_TRUE(c);
  const Transform T_camera_sphere = make_transform(rotation_from_rotvec(Vec3(0.2, 0.4, 0.1)), Vec3(0.1, -0.05, 1.8));
  const std::size_t sphere = c->add_mesh(make_sphere(0.25, 24, 48));
  Frame f;
  f.mode = OutputMode::luma_key;
  f.occlusion = Occlusion::none;
  f.unlit = true;
  f.bounds_colour = Vec3(1.0, 0.0, 0.0);
  f.virtual_objects = {{sphere, T_camera_sphere, Vec3(0.0, 0.0, 1.0)}};
  ASSERT_TRUE(c->render(f));
  const auto without = c->read_rgba();
  f.virtual_objects[0].show_bounds = true;
  ASSERT_TRUE(c->render(f));
  const auto rgba = c->read_rgba();
  std::vector<bool> line(static_cast<std::size_t>(kSize.width * kSize.height));
  std::size_t red_without = 0;
  for (std::size_t i = 0; i < line.size(); ++i) {
    line[i] = rgba[4 * i] > 127;
    red_without += without[4 * i] > 127;
  }
  EXPECT_EQ(red_without, 0u);  // off by default
  expect_lines_on(projected_box_edges(camera(kSize), Vec3::Constant(0.5), T_camera_sphere), line, "bounds");
}

// --- culling and the depth footprint -----------------------------------------------------

TEST_F(Render, ClosedMeshesShowTheirNearSideAndOpenOnesAreNotCulled) {
  auto c = compositor(kSize);
  ASSERT_TRUE(c);
  const Intrinsics k = camera(kSize);
  const Vec3 centre((200 - k.cx) / k.fx * 2.0, (150 - k.cy) / k.fy * 2.0, 2.0);  // on pixel (200, 150)
  Frame f;
  f.mode = OutputMode::luma_key;
  f.occlusion = Occlusion::none;
  f.virtual_objects = {{c->add_mesh(make_sphere(0.3, 64, 128)), make_transform(Quat::Identity(), centre)}};
  ASSERT_TRUE(c->render(f));
  const auto z = c->read_camera_z();
  // The ray through the sphere's centre pixel meets it at |centre| - r along the ray.
  const double along = centre.norm() - 0.3;
  const double z_near = along * centre.z() / centre.norm();
  EXPECT_NEAR(z[static_cast<std::size_t>(150 * kSize.width + 200)], z_near, 0.002);

  // A box without its face towards the camera: its far inside face must still be drawn.
  Mesh open = make_box(Vec3::Constant(0.4));
  open.indices.erase(open.indices.begin() + 24, open.indices.begin() + 30);  // the -z face
  open.closed = is_closed(open);
  ASSERT_FALSE(open.closed);
  f.virtual_objects = {{c->add_mesh(open), make_transform(Quat::Identity(), centre)}};
  ASSERT_TRUE(c->render(f));
  const auto z_open = c->read_camera_z();
  EXPECT_NEAR(z_open[static_cast<std::size_t>(150 * kSize.width + 200)], centre.z() + 0.2, 0.002);

  // A closed room around the camera: from inside, its walls are back faces, and they
  // must still be drawn (the far wall at Z = 2 m on every pixel).
  f.virtual_objects = {{c->add_mesh(make_box(Vec3(3.0, 3.0, 4.0))), Transform::Identity()}};
  ASSERT_TRUE(c->render(f));
  const auto z_room = c->read_camera_z();
  EXPECT_NEAR(z_room[static_cast<std::size_t>(150 * kSize.width + 200)], 2.0, 0.002);
}

TEST_F(Render, WritingRealDepthOnlyUnderVirtualObjectsChangesNoPixel) {
  const Intrinsics k = camera(kSize);
  const DepthMap depth = ray_cast_depth(k, kSize, Box{{8.0, 8.0, 0.01}, make_transform(Quat::Identity(), Vec3(0, 0, 2.3))});
  auto c = compositor(kSize);
  ASSERT_TRUE(c);
  Frame f;
  f.mode = OutputMode::luma_key;
  f.occlusion = Occlusion::depth;
  f.depth = &depth;
  f.virtual_objects = {{c->add_mesh(make_box(kVirtual.size)), kVirtual.T_camera_box, Vec3(0.9, 0.6, 0.3)}};
  ASSERT_TRUE(c->render(f));
  const auto restricted = c->read_rgba();
  const auto z_restricted = c->read_camera_z();
  f.real_depth_everywhere = true;
  ASSERT_TRUE(c->render(f));
  const auto everywhere = c->read_rgba();
  const auto z_everywhere = c->read_camera_z();
  EXPECT_EQ(restricted, everywhere);
  std::size_t real_everywhere = 0, real_restricted = 0;
  for (std::size_t i = 0; i < z_everywhere.size(); ++i) {
    real_everywhere += std::abs(z_everywhere[i] - depth.z_m[i]) < 1e-3 || z_everywhere[i] < depth.z_m[i];
    real_restricted += z_restricted[i] > 0;
  }
  EXPECT_EQ(real_everywhere, z_everywhere.size());  // the wall (or the box in front) everywhere
  EXPECT_LT(real_restricted, z_restricted.size() / 2);  // only around the virtual box
  EXPECT_GT(real_restricted, 1000u);

  // A depth map at half the resolution (as depth sensors give): the texels under the
  // region are found by scaling, and still no pixel changes.
  Intrinsics half = k;
  half.fx /= 2;
  half.fy /= 2;
  half.cx = (k.cx + 0.5) / 2 - 0.5;
  half.cy = (k.cy + 0.5) / 2 - 0.5;
  const DepthMap coarse = ray_cast_depth(half, {kSize.width / 2, kSize.height / 2}, kReal);
  f.depth = &coarse;
  f.real_depth_everywhere = false;
  ASSERT_TRUE(c->render(f));
  const auto coarse_restricted = c->read_rgba();
  f.real_depth_everywhere = true;
  ASSERT_TRUE(c->render(f));
  EXPECT_EQ(coarse_restricted, c->read_rgba());
}

TEST_F(Render, TheFootprintChangesNoPixelWithSoftEdgesOrAnObjectAtTheNearPlane) {
  const Intrinsics k = camera(kSize);
  const Box wall{{8.0, 8.0, 0.01}, make_transform(Quat::Identity(), Vec3(0, 0, 2.3))};
  const Box near_wall{{8.0, 8.0, 0.01}, make_transform(Quat::Identity(), Vec3(0, 0, 0.5))};
  const DepthMap depth = ray_cast_depth(k, kSize, kReal);
  const DepthMap near_depth = ray_cast_depth(k, kSize, near_wall);
  // A box that reaches behind the near plane and off the left edge of the image.
  const Transform T_camera_close = make_transform(Quat::Identity(), Vec3(-0.25, 0.05, 0.12));
  for (const OcclusionEdge edges : {OcclusionEdge::hard, OcclusionEdge::soft})
    for (const Occlusion mode : {Occlusion::depth, Occlusion::model})
      for (const bool close : {false, true}) {
        auto c = compositor(kSize);
        ASSERT_TRUE(c);
        const std::size_t real = c->add_mesh(make_box(kReal.size)), plane = c->add_mesh(make_box(wall.size));
        const std::size_t virt = c->add_mesh(make_box(kVirtual.size)), small = c->add_mesh(make_box(Vec3::Constant(0.1)));
        Frame f;
        f.mode = OutputMode::luma_key;
        f.occlusion = mode;
        f.edges = edges;
        // First a frame whose real world is a wall near the camera everywhere: anything
        // the footprint failed to refresh would still hold it.
        f.depth = &near_depth;
        f.real = {{plane, near_wall.T_camera_box}};
        f.virtual_objects = {{virt, kVirtual.T_camera_box, Vec3(0.9, 0.6, 0.3)}};
        f.real_depth_everywhere = true;
        ASSERT_TRUE(c->render(f));
        f.depth = &depth;
        f.real = {{real, kReal.T_camera_box}};
        if (close) f.virtual_objects.push_back({small, T_camera_close, Vec3(0.2, 0.9, 0.4)});
        f.real_depth_everywhere = false;
        ASSERT_TRUE(c->render(f));
        const auto restricted = c->read_rgba();
        f.real_depth_everywhere = true;
        ASSERT_TRUE(c->render(f));
        EXPECT_EQ(restricted, c->read_rgba()) << (edges == OcclusionEdge::soft ? "soft " : "hard ")
                                              << (mode == Occlusion::depth ? "depth" : "model")
                                              << (close ? " with a box at the near plane" : "");
      }
}

// Motion to photon: a pose moved just before the virtual pass (Frame::before_virtual) is
// drawn exactly as a frame rendered at that pose from the start, occlusion included, as
// long as it stays within the late margin of the pose the footprint was computed from.
TEST_F(Render, ALatePoseIsDrawnAsAFrameRenderedAtItFromTheStart) {
  const Intrinsics k = camera(kSize);
  const DepthMap depth = ray_cast_depth(k, kSize, kReal);
  // 12 mm to the left at 2.35 m: 3 px on screen, within the 16 px margin.
  const Transform T_late = make_transform(Quat(kVirtual.T_camera_box.linear()),
                                          kVirtual.T_camera_box.translation() + Vec3(-0.012, 0.004, 0.0));
  for (const OcclusionEdge edges : {OcclusionEdge::hard, OcclusionEdge::soft})
    for (const Occlusion mode : {Occlusion::depth, Occlusion::model}) {
      auto c = compositor(kSize);
      ASSERT_TRUE(c);
      Frame f;
      f.mode = OutputMode::luma_key;
      f.occlusion = mode;
      f.edges = edges;
      f.depth = &depth;
      f.real = {{c->add_mesh(make_box(kReal.size)), kReal.T_camera_box}};
      f.virtual_objects = {{c->add_mesh(make_box(kVirtual.size)), T_late, Vec3(0.9, 0.6, 0.3)}};
      f.real_depth_everywhere = true;
      ASSERT_TRUE(c->render(f));
      const auto at_late_pose = c->read_rgba();
      f.real_depth_everywhere = false;
      f.virtual_objects[0].T_camera_object = kVirtual.T_camera_box;
      int calls = 0;
      f.before_virtual = [&](std::vector<Instance>& v) {
        ++calls;
        ASSERT_EQ(v.size(), 1u);
        v[0].T_camera_object = T_late;
      };
      ASSERT_TRUE(c->render(f));
      EXPECT_EQ(calls, 1);
      const auto moved_late = c->read_rgba();
      EXPECT_EQ(at_late_pose, moved_late) << (edges == OcclusionEdge::soft ? "soft " : "hard ")
                                          << (mode == Occlusion::depth ? "depth" : "model");
      f.before_virtual = nullptr;
      ASSERT_TRUE(c->render(f));
      EXPECT_NE(at_late_pose, c->read_rgba()) << "the early pose is drawn elsewhere";
    }
}

TEST_F(Render, ALateUpdateNamingAMeshThatIsNotThereIsRefused) {
  auto c = compositor(kSize);
  ASSERT_TRUE(c);
  Frame f;
  f.virtual_objects = {{c->add_mesh(make_box(kVirtual.size)), kVirtual.T_camera_box, Vec3(0.9, 0.6, 0.3)}};
  f.before_virtual = [](std::vector<Instance>& v) { v[0].mesh = 7; };
  const auto r = c->render(f);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message, "before_virtual named mesh 7 of 1");
}

}  // namespace
}  // namespace arkiosk::render
