// Model-based collision through FCL: a cube against a table top and a wall, at poses
// whose answer is known analytically (gaps, overlaps, clearances of boxes).
#include "arkiosk/physics/model_world.hpp"

#include <cmath>

#include <gtest/gtest.h>

#include "analytic_scene.hpp"
#include "arkiosk/physics/gravity.hpp"

namespace arkiosk::physics {
namespace {

// A box of `size` centred on its frame's origin, as 12 outward triangles.
TriangleMesh box(const Vec3& size) {
  TriangleMesh m;
  const Vec3 h = size / 2;
  for (int i = 0; i < 8; ++i) m.vertices.emplace_back(i & 1 ? h.x() : -h.x(), i & 2 ? h.y() : -h.y(), i & 4 ? h.z() : -h.z());
  const std::uint32_t faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : faces) {
    m.triangles.push_back({f[0], f[1], f[2]});
    m.triangles.push_back({f[0], f[2], f[3]});
  }
  return m;
}

Transform at(double x, double y, double z, const Quat& q = Quat::Identity()) {
  return make_transform(q, Vec3(x, y, z));
}

class ModelWorldTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // A table top 1.6 x 0.9 m, 5 cm thick, its top at z = 0.75; a wall at y = 2.
    const RealModel real[] = {{"table top", box({1.6, 0.9, 0.05}), at(0, 0, 0.725)},
                              {"wall", box({6, 0.1, 3}), at(0, 2.05, 1.5)}};
    auto w = ModelWorld::create(real);
    ASSERT_TRUE(w) << w.error().message;
    world_ = std::move(*w);
    auto id = world_->add_object(box({0.1, 0.1, 0.1}), "cube");
    ASSERT_TRUE(id) << id.error().message;
    cube_ = *id;
  }
  std::unique_ptr<ModelWorld> world_;
  int cube_ = -1;
};

TEST_F(ModelWorldTest, ACubeAboveTheTableIsFreeAtItsGap) {
  const ModelContact c = world_->query(cube_, at(0.2, 0.1, 0.75 + 0.05 + 0.01), true);
  EXPECT_FALSE(c.collides);
  EXPECT_NEAR(c.clearance_m, 0.01, 1e-6);
}

TEST_F(ModelWorldTest, ACubeSunkIntoTheTopOrTheWallCollidesNamingIt) {
  ModelContact c = world_->query(cube_, at(0.2, 0.1, 0.75 + 0.05 - 0.002));
  EXPECT_TRUE(c.collides);
  EXPECT_EQ(c.with, "table top");
  // Turned 30 degrees about x, the cube's lowest edge reaches 0.0683 m below its centre.
  const Quat tilt(Eigen::AngleAxisd(0.5235987755982988, Vec3::UnitX()));
  EXPECT_FALSE(world_->query(cube_, at(0, 0, 0.75 + 0.0684, tilt)).collides);
  EXPECT_TRUE(world_->query(cube_, at(0, 0, 0.75 + 0.0682, tilt)).collides);
  c = world_->query(cube_, at(0, 2.0 - 0.049, 1.2));
  EXPECT_TRUE(c.collides);
  EXPECT_EQ(c.with, "wall");
}

TEST_F(ModelWorldTest, ClearanceIsTheNearestModel) {
  // 0.3 m in front of the wall's face (y = 2), far above the table.
  const ModelContact c = world_->query(cube_, at(0, 2.0 - 0.05 - 0.3, 2.5), true);
  EXPECT_FALSE(c.collides);
  EXPECT_NEAR(c.clearance_m, 0.3, 1e-6);
}

TEST(ModelWorld, BadMeshesAreNamed) {
  RealModel empty{"nothing", {}, Transform::Identity()};
  auto w = ModelWorld::create(std::span(&empty, 1));
  ASSERT_FALSE(w);
  EXPECT_NE(w.error().message.find("model 'nothing': its mesh has no triangles"), std::string::npos);
  RealModel bad{"bad", box({1, 1, 1}), Transform::Identity()};
  bad.mesh.triangles[3][1] = 8;
  w = ModelWorld::create(std::span(&bad, 1));
  ASSERT_FALSE(w);
  EXPECT_NE(w.error().message.find("triangle 3 names vertex 8 of 8"), std::string::npos) << w.error().message;
}

// Fig. 6.2 both ways: a tilted box dropped onto a table slab settles on three contacts,
// level, on the top, against the registered table model (FCL) and against the table's
// depth map (the depth world); and the two rest poses agree.
TEST(ModelCollisionWorld, ADroppedBoxRestsOnTheTableModelAsOnItsDepthMap) {
  Intrinsics k;
  k.fx = k.fy = 1000.0;
  k.cx = 639.5;
  k.cy = 120.0;
  const ImageSize size{1280, 720};
  // The table slab in the camera's frame (y down): its top at y = 0.40.
  const Transform T_camera_table = at(0, 0.45, 1.4);
  const Vec3 half(0.35, 0.05, 0.5);
  const RealModel table{"table", box(2 * half), T_camera_table};
  const Vec3 size_box(0.16, 0.08, 0.12);
  auto model = ModelCollisionWorld::create(std::span(&table, 1), box(size_box), Transform::Identity());
  ASSERT_TRUE(model) << model.error().message;
  const auto depth = DepthCollider::create(k, test::render(k, size, {}, {test::Solid{T_camera_table, half}}));
  ASSERT_TRUE(depth);
  const auto vertices = test::box_vertices(size_box, 16);
  const PointSet set = *PointSet::bounding_box(vertices);
  auto depth_world = DepthWorld::create(*depth, set, {});
  ASSERT_TRUE(depth_world);
  const Body body = Body::of(set.bounds());
  const Transform drops[] = {
      make_transform(Quat(rotation_from_rotvec(Vec3(test::deg(10), 0, 0)) * rotation_from_rotvec(Vec3(0, 0, test::deg(25)))),
                     Vec3(0.05, 0.22, 1.35)),
      make_transform(Quat(rotation_from_rotvec(Vec3(test::deg(-25), 0, 0)) * rotation_from_rotvec(Vec3(0, 0, test::deg(-10)))),
                     Vec3(0.10, 0.20, 1.45))};
  for (const Transform& start : drops) {
    auto by_model = settle(**model, body, start, k);
    auto by_depth = settle(*depth_world, body, start, k);
    ASSERT_TRUE(by_model && by_depth);
    double lowest = -1e9;
    for (int i = 0; i < 8; ++i) lowest = std::max(lowest, (by_model->T_camera_object * set.bounds().corner(i).cast<double>()).y());
    double level = 0;
    for (int a = 0; a < 3; ++a) level = std::max(level, std::abs(by_model->T_camera_object.linear().col(a).y()));
    const double tilt_deg = std::acos(std::min(1.0, level)) * 180 / M_PI;
    const double apart_mm = (by_model->T_camera_object.translation() - by_depth->T_camera_object.translation()).norm() * 1e3;
    const double apart_deg = angle_between(Quat(by_model->T_camera_object.linear()), Quat(by_depth->T_camera_object.linear())) * 180 / M_PI;
    std::printf("model world: %s, %d contacts, %lld steps, lowest corner %+.2f mm above the top, %.2f deg off level; "
                "%.2f mm and %.2f deg from the depth world's rest\n",
                to_string(by_model->stop), by_model->contact_count, static_cast<long long>(by_model->steps),
                (0.40 - lowest) * 1e3, tilt_deg, apart_mm, apart_deg);
    EXPECT_EQ(by_model->stop, SettleStop::resting) << describe(by_model->stop);
    EXPECT_EQ(by_model->contact_count, 3);
    EXPECT_LE(std::abs(0.40 - lowest), 0.002);
    EXPECT_LE(tilt_deg, 2.0);
    EXPECT_LE(apart_mm, 5.0);
    EXPECT_LE(apart_deg, 2.0);
  }
}


// A box dropped with its centre beyond the table's edge must not rest there: FCL's point
// for two crossing triangles can be a corner of the box's face hanging in the air, so
// every contact the world reports has to lie on the table. Settling has no sliding, so it
// ends by its step limit (or stuck) rather than resting, and never on air.
TEST(ModelCollisionWorld, ContactsLieOnTheRealSurfaceSoABoxOverAnEdgeDoesNotRestOnAir) {
  Intrinsics k;
  k.fx = k.fy = 1000.0;
  k.cx = 639.5;
  k.cy = 120.0;
  const Vec3 half(0.35, 0.05, 0.5);  // x in [-0.35, 0.35]; the top at y = 0.40
  const RealModel table{"table", box(2 * half), at(0, 0.45, 1.4)};
  const Vec3 size_box(0.12, 0.12, 0.12);
  auto model = ModelCollisionWorld::create(std::span(&table, 1), box(size_box), Transform::Identity());
  ASSERT_TRUE(model) << model.error().message;
  const auto vertices = test::box_vertices(size_box, 2);
  const Body body = Body::of(*bounds_of(vertices));
  GravityOptions options;
  options.max_steps = 3000;
  // Centre 3 cm beyond the edge, turned 20 degrees about the vertical (y).
  const Transform start = make_transform(Quat(rotation_from_rotvec(Vec3(0, test::deg(20), 0))), Vec3(0.38, 0.25, 1.4));
  auto r = settle(**model, body, start, k, options);
  ASSERT_TRUE(r) << r.error().message;
  std::printf("over the edge: %s, %d contacts, %lld steps, %d releases\n", to_string(r->stop), r->contact_count,
              static_cast<long long>(r->steps), r->releases);
  EXPECT_FALSE(r->stop == SettleStop::resting && r->stable) << "rested with its centre over the air";
  for (int i = 0; i < r->contact_count; ++i) {
    EXPECT_LE(r->contacts_camera[i].x(), 0.35 + 1e-3) << "contact " << i << " beyond the table's edge";
  }
}

}  // namespace
}  // namespace arkiosk::physics
