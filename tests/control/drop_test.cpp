// The paper's Fig. 6.2 on the `table` scene: three of its virtual objects (the block,
// the bottle and a chair, lifted from the floor) dropped from different heights and
// tilts come to rest on the tabletop with three contacts, against the depth map rendered from the registered
// models and against the registered table model itself (FCL), with the same result. The
// tabletop plane comes from the scene's table mesh, not from the depth map; gravity is
// the world's down, given in screen space as the paper does.
#include "arkiosk/control/control.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <unistd.h>

#include <filesystem>

#include <gtest/gtest.h>

#include "../render/gltf_truth.hpp"

namespace arkiosk::control {
namespace {

struct Table {
  render::Scene scene;
  DepthMap depth;
  double top_z = 0.0;  // the tabletop plane, world z (z is up in the scene)
};

[[noreturn]] void die(const std::string& why) {
  std::fprintf(stderr, "the table scene: %s\n", why.c_str());
  std::abort();
}

Table table_of(render::Scene scene) {
    Table out;
    out.scene = std::move(scene);
    auto depth = scene_depth_map(out.scene, std::nullopt);
    if (!depth) die(depth.error().message);
    out.depth = std::move(*depth);
    out.top_z = -1e9;
    for (const auto& o : out.scene.real)
      if (o.name == "table")
        for (const auto& p : o.mesh.positions) out.top_z = std::max(out.top_z, (o.T_world_object * p.cast<double>()).z());
    return out;
}

const Table& table() {
  static const Table t = [] {
    auto scene = render::load_named_scene(ARKIOSK_TEST_SCENES "/table.json");
    if (!scene) die(scene.error().message);
    return table_of(std::move(*scene));
  }();
  return t;
}

struct Drop {
  const char* object;
  double height_m;  // of the lowest vertex above the tabletop at the start
  Vec3 turn_deg;    // rotation vector, world frame
  double x = NAN, y = NAN;  // where over the table (world); NaN: the scene's place
};

struct Rest {
  DropOutcome o;
  double lowest_mm = 0;        // the lowest vertex above the top
  double worst_contact_mm = 0; // the contact farthest from the top's plane
  double face_deg = 0;         // the supporting face (the contacts' plane) off level
};

Rest drop(const Drop& d, DropWorld world, const Table& t = table()) {
  auto found = find_virtual(t.scene, d.object);
  if (!found) die(found.error().message);
  const auto* object = *found;
  DropRequest r;
  r.object = d.object;
  r.world = world;
  r.gravity.gravity_screen = t.scene.T_world_camera.linear().transpose() * Vec3(0, 0, -1);
  Transform start = object->T_world_object;
  start.linear() = rotation_from_rotvec(d.turn_deg * (M_PI / 180.0)) * start.linear();
  double lowest = 1e9;
  for (const auto& p : object->mesh.positions) lowest = std::min(lowest, (start * p.cast<double>()).z());
  start.translation().z() += t.top_z + d.height_m - lowest;
  if (std::isfinite(d.x)) start.translation().x() = d.x;
  if (std::isfinite(d.y)) start.translation().y() = d.y;
  r.T_world_start = start;
  auto o = drop_object(t.scene, r, &t.depth);
  if (!o) die(o.error().message);
  Rest rest{*o};
  lowest = 1e9;
  for (const auto& p : object->mesh.positions) lowest = std::min(lowest, (o->T_world_rest * p.cast<double>()).z());
  rest.lowest_mm = (lowest - t.top_z) * 1e3;
  for (int i = 0; i < o->result.contact_count; ++i)
    rest.worst_contact_mm = std::max(rest.worst_contact_mm, std::abs(o->contacts_world[i].z() - t.top_z) * 1e3);
  if (o->result.contact_count == 3) {
    const Vec3 n = (o->contacts_world[1] - o->contacts_world[0]).cross(o->contacts_world[2] - o->contacts_world[0]);
    rest.face_deg = std::acos(std::min(1.0, std::abs(n.normalized().z()))) * 180.0 / M_PI;
  }
  return rest;
}

TEST(Fig62, ThreeObjectsDroppedOntoTheTableRestOnThreeContactsTheSameByDepthMapAndByModel) {
  ASSERT_NEAR(table().top_z, 0.75, 0.05) << "the table scene changed";
  const Drop drops[] = {
      {"block", 0.10, Vec3(20, 10, 0)},
      {"bottle", 0.25, Vec3(12, -8, 30)},
      {"chair 1", 0.40, Vec3(6, -10, 25), -0.3, 0.6},  // lifted from the floor onto the table
  };
  for (const Drop& d : drops) {
    SCOPED_TRACE(d.object);
    const Rest by_depth = drop(d, DropWorld::depth);
    const Rest by_model = drop(d, DropWorld::model);
    for (const Rest* r : {&by_depth, &by_model}) {
      const auto& res = r->o.result;
      std::printf("%-6s from %.2f m, %-44s %s, %d contacts, %lld steps, %.1f ms: lowest vertex %+.2f mm above the "
                  "top, contacts within %.2f mm of it, supporting face %.2f deg off level\n",
                  d.object, d.height_m, r->o.world.substr(0, 44).c_str(), physics::to_string(res.stop),
                  res.contact_count, static_cast<long long>(res.steps), res.seconds * 1e3, r->lowest_mm,
                  r->worst_contact_mm, r->face_deg);
      EXPECT_EQ(res.stop, physics::SettleStop::resting) << physics::describe(res.stop);
      EXPECT_EQ(res.contact_count, 3);
      EXPECT_TRUE(res.stable);
      EXPECT_LE(std::abs(r->lowest_mm), 2.0);
      EXPECT_LE(r->worst_contact_mm, 2.0);
      EXPECT_LE(r->face_deg, 2.0);
    }
    const double apart_mm = (by_depth.o.T_world_rest.translation() - by_model.o.T_world_rest.translation()).norm() * 1e3;
    const double apart_deg = angle_between(Quat(by_depth.o.T_world_rest.linear()), Quat(by_model.o.T_world_rest.linear())) *
                             180.0 / M_PI;
    std::printf("%-6s depth map and model rests %.2f mm and %.2f deg apart\n", d.object, apart_mm, apart_deg);
    EXPECT_LE(apart_mm, 3.0);
    EXPECT_LE(apart_deg, 2.0);
  }
}

// The same table and block as glTF files (each under a node hierarchy that load_gltf
// has to undo): the block rests where the scene's own meshes put it, against the depth
// map rendered from the glTF table and against the glTF table itself.
TEST(Fig62, GltfMeshesCollideAndFallAsTheSameMeshesDo) {
  render::Scene scene = table().scene;
  const auto dir = std::filesystem::temp_directory_path() / ("arkiosk-drop-gltf-" + std::to_string(::getpid()));
  const Transform hierarchy = make_transform(rotation_from_rotvec(Vec3(0.4, -0.2, 0.9)), Vec3(0.3, 0.1, -0.2));
  int replaced = 0;
  for (auto* list : {&scene.real, &scene.virtual_objects})
    for (auto& o : *list) {
      if (o.name != "table" && o.name != "block") continue;
      const auto file = render::test::write_gltf(dir / (o.name + ".gltf"),
                                                 render::test::gltf_of(o.mesh, hierarchy, Vec3(1.5, 0.5, 2.0), nullptr));
      auto m = render::load_gltf(file);
      ASSERT_TRUE(m) << m.error().message;
      ASSERT_EQ(m->mesh.triangles(), o.mesh.triangles());
      o.mesh = std::move(m->mesh);
      o.look = std::make_shared<const render::PbrLook>(std::move(m->look));
      ++replaced;
    }
  ASSERT_EQ(replaced, 2);
  const Table gltf = table_of(std::move(scene));
  const Drop d{"block", 0.10, Vec3(20, 10, 0)};
  for (DropWorld world : {DropWorld::depth, DropWorld::model}) {
    const Rest mesh = drop(d, world), from_gltf = drop(d, world, gltf);
    const double apart_mm = (mesh.o.T_world_rest.translation() - from_gltf.o.T_world_rest.translation()).norm() * 1e3;
    const double apart_deg =
        angle_between(Quat(mesh.o.T_world_rest.linear()), Quat(from_gltf.o.T_world_rest.linear())) * 180.0 / M_PI;
    std::printf("glTF block on the glTF table (%s): %s, %d contacts, lowest vertex %+.2f mm; %.3f mm and %.3f deg from "
                "the scene's own meshes' rest\n",
                std::string(name_of(world)).c_str(), physics::to_string(from_gltf.o.result.stop), from_gltf.o.result.contact_count,
                from_gltf.lowest_mm, apart_mm, apart_deg);
    EXPECT_EQ(from_gltf.o.result.stop, physics::SettleStop::resting);
    EXPECT_EQ(from_gltf.o.result.contact_count, 3);
    EXPECT_LE(std::abs(from_gltf.lowest_mm), 2.0);
    EXPECT_LE(apart_mm, 0.5);
    EXPECT_LE(apart_deg, 0.2);
  }
  std::filesystem::remove_all(dir);
}

TEST(Drop, AnUnknownObjectIsNamedWithThoseThereAre) {
  DropRequest r;
  r.object = "teapot";
  auto o = drop_object(table().scene, r, &table().depth);
  ASSERT_FALSE(o);
  EXPECT_NE(o.error().message.find("'teapot'"), std::string::npos) << o.error().message;
  EXPECT_NE(o.error().message.find("'block'"), std::string::npos) << o.error().message;
  r.object = "block";
  EXPECT_FALSE(drop_object(table().scene, r, nullptr)) << "the depth world needs a map";
}

}  // namespace
}  // namespace arkiosk::control
