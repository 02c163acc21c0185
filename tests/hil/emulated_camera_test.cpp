// The emulated camera at 1280x720: its ground-truth depth against an analytic ray cast of
// the same boxes and planes (within 1 mm), its object masks against the ray cast's
// nearest object, the colour frame, and the camera and a real object that follow the
// tracker's receivers.
#include "arkiosk/hil_camera/emulated_camera.hpp"

#include <gtest/gtest.h>

#include "../render/render_truth.hpp"

namespace arkiosk::hil {
namespace {

using render::test::Box;
using render::test::hit;

const ImageSize kSize{1280, 720};

Intrinsics intrinsics() {
  Intrinsics k;
  k.fx = 1000;
  k.fy = 1002;
  k.cx = 641.3;
  k.cy = 358.6;
  return k;
}

// A room in the camera's frame at the identity pose (x right, y down, z forward): a
// floor 1.2 m below, a wall 4 m ahead, and a box on the floor, turned.
struct World {
  std::vector<Box> boxes = {
      {{6.0, 0.02, 8.0}, make_transform(Quat::Identity(), Vec3(0.0, 1.21, 3.0))},
      {{6.0, 3.0, 0.05}, make_transform(Quat::Identity(), Vec3(0.0, 0.0, 4.025))},
      {{0.6, 0.5, 0.4}, make_transform(rotation_from_rotvec(Vec3(0.0, 0.5, 0.0)), Vec3(-0.3, 0.95, 2.5))}};
  render::Scene scene() const {
    render::Scene s;
    s.intrinsics = intrinsics();
    s.size = kSize;
    s.clip = {0.1, 20.0};
    const Vec3 colours[3] = {Vec3(0.5, 0.4, 0.3), Vec3(0.7, 0.7, 0.65), Vec3(0.8, 0.2, 0.1)};
    for (std::size_t i = 0; i < boxes.size(); ++i)
      s.real.push_back({"box " + std::to_string(i), render::make_box(boxes[i].size), boxes[i].T_camera_box, colours[i],
                        render::Material::plain, std::nullopt, {}});
    return s;
  }
  // The boxes as seen from T_world_camera.
  std::vector<Box> seen_from(const Transform& T_world_camera) const {
    std::vector<Box> out;
    for (const Box& b : boxes) out.push_back({b.size, T_world_camera.inverse() * b.T_camera_box});
    return out;
  }
  // The nearest of `seen` along pixel (u, v)'s ray: its Z and number.
  static std::pair<double, int> cast(const std::vector<Box>& seen, const Intrinsics& k, double u, double v) {
    double best = 0;
    int id = 0;
    for (std::size_t i = 0; i < seen.size(); ++i) {
      if (const auto z = hit(seen[i], k, u, v); z && (id == 0 || *z < best)) {
        best = *z;
        id = static_cast<int>(i) + 1;
      }
    }
    return {best, id};
  }
};

class EmulatedCameraTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto gl = render::HeadlessGl::create();
    ASSERT_TRUE(gl) << gl.error().message;
    gl_ = std::move(*gl);
  }
  std::unique_ptr<render::HeadlessGl> gl_;
};

void expect_truth(EmulatedCamera& camera, const World& world, const Transform& T_world_camera) {
  auto frame = camera.next(1'000'000'000);
  ASSERT_TRUE(frame) << frame.error().message;
  const GroundTruth& t = camera.truth();
  // The ray cast of every pixel once (it is the slow part under the sanitizers).
  const std::vector<Box> seen = world.seen_from(T_world_camera);
  const Intrinsics k = intrinsics();
  std::vector<std::pair<double, int>> cast(static_cast<std::size_t>(kSize.width * kSize.height));
  for (int v = 0; v < kSize.height; ++v)
    for (int u = 0; u < kSize.width; ++u) cast[static_cast<std::size_t>(v * kSize.width + u)] = World::cast(seen, k, u, v);
  double worst = 0;
  std::size_t compared = 0, same_object = 0, lit = 0;
  for (int v = 1; v + 1 < kSize.height; ++v)
    for (int u = 1; u + 1 < kSize.width; ++u) {
      const auto i = static_cast<std::size_t>(v * kSize.width + u);
      const auto [z, id] = cast[i];
      bool edge = false;  // where the nearest object changes, the raster and the cast may differ
      for (int dv = -1; dv <= 1 && !edge; ++dv)
        for (int du = -1; du <= 1 && !edge; ++du)
          edge = cast[static_cast<std::size_t>((v + dv) * kSize.width + u + du)].second != id;
      if (edge) continue;
      ++compared;
      same_object += t.object[i] == id;
      if (id != 0) worst = std::max(worst, std::abs(t.depth.z_m[i] - z));
      else EXPECT_EQ(t.depth.z_m[i], 0.0f);
      lit += id != 0 && frame->image.planes[0].data[3 * i] > 0;
    }
  std::printf("%zu pixels: object mask agrees on %zu; worst depth error %.4f mm; %zu lit\n", compared, same_object,
              1e3 * worst, lit);
  EXPECT_GT(compared, static_cast<std::size_t>(0.9 * kSize.width * kSize.height));
  EXPECT_EQ(same_object, compared);
  EXPECT_LT(worst, 0.001);
  EXPECT_GT(lit, compared / 2);
}

TEST_F(EmulatedCameraTest, GroundTruthDepthAndMasksMatchARayCastAt720p) {
  const World world;
  auto camera = EmulatedCamera::create(world.scene(), 0.0);
  ASSERT_TRUE(camera) << camera.error().message;
  expect_truth(**camera, world, Transform::Identity());
  // The camera moves as its tracker receiver would: half a metre back, a little turned.
  const Transform moved = make_transform(rotation_from_rotvec(Vec3(0.05, -0.1, 0.0)), Vec3(0.2, -0.1, -0.5));
  (*camera)->set_pose(moved);
  expect_truth(**camera, world, moved);
  EXPECT_EQ((*camera)->status().frames, 2u);
}

TEST_F(EmulatedCameraTest, FollowsTheRigsReceiversAtEachFramesCaptureTime) {
  // The camera walks toward the wall at 5 cm/s from now, as its receiver carries it,
  // and the box rides on the object receiver, sliding right at 10 cm/s: each frame,
  // 1 s apart (or more where rendering is slower, as under the sanitizers or qemu-user),
  // must be rendered with both at the poses of its own timestamp. Slow enough that the
  // box stays in view for 8 s: the arm64 build's frames under qemu take over a second.
  World world;
  render::Scene scene = world.scene();
  scene.rig = render::TrackerRig{make_transform(rotation_from_rotvec(Vec3(0.0, 0.0, 0.1)), Vec3(0.1, 0.0, 0.0)),
                                 make_transform(Quat::Identity(), Vec3(0.0, 0.02, 0.0)), {}};
  const Transform mount = make_transform(rotation_from_rotvec(Vec3(0.0, 0.3, 0.0)), Vec3(0.0, 0.1, 0.0));
  scene.real[2].T_rcv_object = mount;
  auto camera = EmulatedCamera::create(scene, 1.0);
  ASSERT_TRUE(camera) << camera.error().message;
  const TimeNs start_ns = monotonic_ns();
  const Transform T_tracker_world = scene.rig->T_world_tracker.inverse();
  const auto path = [&, start_ns](TimeNs t_ns) -> std::optional<RigPoses> {
    const double s = ns_to_s(t_ns - start_ns);
    const Transform camera_world = make_transform(rotation_from_rotvec(Vec3(0.0, 0.05, 0.0)), Vec3(0.0, 0.0, 0.05 * s));
    const Transform box_world = make_transform(rotation_from_rotvec(Vec3(0.0, 0.5, 0.0)), Vec3(-0.3 + 0.1 * s, 0.95, 2.5));
    return RigPoses{T_tracker_world * camera_world * scene.rig->T_rcv_camera.inverse(),
                    T_tracker_world * box_world * mount.inverse()};
  };
  (*camera)->follow(path);
  const Intrinsics k = intrinsics();
  std::vector<double> wall_z, box_u;
  for (int f = 0; f < 3; ++f) {
    auto frame = (*camera)->next(5'000'000'000);
    ASSERT_TRUE(frame) << frame.error().message;
    const GroundTruth& t = (*camera)->truth();
    const RigPoses at = *path(frame->t_ns);
    const Transform expected = scene.rig->T_world_tracker * at.camera_rcv * scene.rig->T_rcv_camera;
    EXPECT_TRUE(t.T_world_camera.isApprox(expected, 1e-9)) << "frame " << f;
    ASSERT_EQ(t.T_world_real.size(), 3u);
    world.boxes[2].T_camera_box = scene.rig->T_world_tracker * at.object_rcv * mount;
    EXPECT_TRUE(t.T_world_real[2].isApprox(world.boxes[2].T_camera_box, 1e-9)) << "frame " << f;
    EXPECT_TRUE(t.T_world_real[1].isApprox(world.boxes[1].T_camera_box, 1e-12)) << "the wall is not tracked";
    const auto seen = world.seen_from(expected);
    // The wall straight ahead, at the pixel above the box: its depth from the ray cast.
    const int u = 900, v = 200;
    const auto [z, id] = World::cast(seen, k, u, v);
    ASSERT_EQ(id, 2) << "the pixel should see the wall";
    EXPECT_NEAR(t.depth.z_m[static_cast<std::size_t>(v * kSize.width + u)], z, 0.001) << "frame " << f;
    wall_z.push_back(z);
    // The moved box: the frame's depth and mask agree with the cast along a row through
    // its upper half (its lower half is below the image).
    const Vec3 upper = seen[2].T_camera_box.translation() - Vec3(0.0, 0.15, 0.0);
    const int row = static_cast<int>(k.fy * upper.y() / upper.z() + k.cy);
    ASSERT_TRUE(row > 0 && row < kSize.height) << "frame " << f;
    int agree = 0, on_box = 0;
    double sum_u = 0;
    for (int c = 0; c < kSize.width; ++c) {
      const auto [zc, idc] = World::cast(seen, k, c, row);
      const std::size_t p = static_cast<std::size_t>(row * kSize.width + c);
      if (idc == 3) {
        ++on_box;
        sum_u += c;
        agree += t.object[p] == 3 && std::abs(t.depth.z_m[p] - zc) < 0.001;
      }
    }
    ASSERT_GT(on_box, 50) << "frame " << f;
    EXPECT_GE(agree, on_box - 2) << "frame " << f;
    box_u.push_back(sum_u / on_box);
  }
  // Frames are at least 1 s apart: the wall at least 10 cm nearer by the third, the box
  // 20 cm (some 80 px) further right.
  EXPECT_LT(wall_z[2], wall_z[0] - 0.08);
  EXPECT_GT(box_u[2], box_u[0] + 40.0);
}

TEST_F(EmulatedCameraTest, ASceneWithNothingRealIsRefused) {
  render::Scene empty;
  empty.intrinsics = intrinsics();
  empty.size = kSize;
  auto camera = EmulatedCamera::create(empty, 30.0);
  ASSERT_FALSE(camera);
  EXPECT_NE(camera.error().message.find("no real objects"), std::string::npos);
}

}  // namespace
}  // namespace arkiosk::hil
