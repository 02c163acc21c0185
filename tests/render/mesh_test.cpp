// Meshes: the generated box and sphere are closed and face outwards; OBJ files load
// (tinyobjloader) in their units, and bad ones are refused naming the file.
#include "arkiosk/render/mesh.hpp"

#include <fstream>

#include <gtest/gtest.h>
#include <unistd.h>

namespace arkiosk::render {
namespace {

// Signed volume by the divergence theorem: positive when every triangle winds
// counter-clockwise seen from outside.
double volume(const Mesh& m) {
  double v = 0;
  for (std::size_t t = 0; t < m.indices.size(); t += 3) {
    const Vec3 a = m.positions[m.indices[t]].cast<double>(), b = m.positions[m.indices[t + 1]].cast<double>(),
               c = m.positions[m.indices[t + 2]].cast<double>();
    v += a.dot(b.cross(c)) / 6.0;
  }
  return v;
}

TEST(Mesh, TheBoxAndSphereAreClosedAndFaceOutwards) {
  EXPECT_NEAR(volume(make_box(Vec3(0.2, 0.3, 0.5))), 0.2 * 0.3 * 0.5, 1e-8);  // float vertices
  const Mesh s = make_sphere(0.5, 64, 128);
  EXPECT_EQ(s.triangles(), 2u * 64 * 128);
  EXPECT_NEAR(volume(s), 4.0 / 3.0 * M_PI * 0.125, 0.002);
}

// The wireframe's edges as unordered position pairs, to compare with what a box has.
std::size_t edge_count(const Mesh& m, double crease_deg = 30.0) { return feature_edges(m, crease_deg).size() / 2; }

TEST(Mesh, ClosedMeshesAreRecognisedAndOpenOrMisWoundOnesAreNot) {
  EXPECT_TRUE(is_closed(make_box(Vec3(0.2, 0.3, 0.5))));
  EXPECT_TRUE(is_closed(make_sphere(0.5, 16, 32)));  // pole triangles are degenerate once welded
  Mesh box = make_box(Vec3(1, 1, 1));
  std::swap(box.indices[1], box.indices[2]);  // one triangle wound inwards
  EXPECT_FALSE(is_closed(box));
  Mesh open = make_box(Vec3(1, 1, 1));
  open.indices.resize(open.indices.size() - 6);  // a face missing
  EXPECT_FALSE(is_closed(open));
  EXPECT_FALSE(is_closed(Mesh{}));
  Mesh inside_out = make_box(Vec3(1, 1, 1));
  for (std::size_t t = 0; t < inside_out.indices.size(); t += 3) std::swap(inside_out.indices[t + 1], inside_out.indices[t + 2]);
  EXPECT_FALSE(is_closed(inside_out));  // consistent, but it faces inwards: culling would hide its front
}

TEST(Mesh, FeatureEdgesAreABoxsTwelveEdgesAndNoneOnASmoothSphere) {
  const Mesh box = make_box(Vec3(0.2, 0.3, 0.5));
  const auto lines = feature_edges(box);
  ASSERT_EQ(lines.size(), 24u);
  for (std::size_t i = 0; i < lines.size(); i += 2) {
    // Each edge of an axis-aligned box changes exactly one coordinate.
    const Eigen::Vector3f d = box.positions[lines[i]] - box.positions[lines[i + 1]];
    EXPECT_EQ((d.array().abs() > 1e-6f).count(), 1) << d.transpose();
  }
  EXPECT_EQ(edge_count(make_sphere(0.5, 32, 64)), 0u);  // neighbours differ by under 6 degrees
  Mesh open = make_box(Vec3(1, 1, 1));
  open.indices.resize(open.indices.size() - 6);
  EXPECT_EQ(edge_count(open), 12u);  // the missing face's rim is a boundary: still 12
  const auto b = bounds(box);
  EXPECT_TRUE(b.min().isApprox(Eigen::Vector3f(-0.1f, -0.15f, -0.25f)));
  EXPECT_TRUE(b.max().isApprox(Eigen::Vector3f(0.1f, 0.15f, 0.25f)));
}

TEST(Mesh, ObjFilesLoadInTheirUnitsAndBadOnesAreNamed) {
  const auto dir = std::filesystem::temp_directory_path() / ("arkiosk-obj-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  {
    std::ofstream f(dir / "tetra.obj");
    f << "# a tetrahedron, millimetres\nv 0 0 0\nv 100 0 0\nv 0 100 0\nv 0 0 100\n"
         "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
    std::ofstream r(dir / "inward.obj");  // the same tetrahedron, every face wound clockwise
    r << "v 0 0 0\nv 100 0 0\nv 0 100 0\nv 0 0 100\nf 1 2 3\nf 1 4 2\nf 1 3 4\nf 2 4 3\n";
    std::ofstream g(dir / "bad.obj");
    g << "v 0 0 0\nf 1 2 3\n";
  }
  const auto m = load_obj(dir / "tetra.obj", 1e-3);
  ASSERT_TRUE(m) << m.error().message;
  EXPECT_EQ(m->triangles(), 4u);
  EXPECT_NEAR(volume(*m), 0.1 * 0.1 * 0.1 / 6.0, 1e-9);
  EXPECT_TRUE(m->closed);  // per-face vertices weld back into a closed tetrahedron
  EXPECT_EQ(edge_count(*m), 6u);
  const auto inward = load_obj(dir / "inward.obj", 1e-3);
  ASSERT_TRUE(inward) << inward.error().message;
  EXPECT_TRUE(inward->closed);  // turned right side out on loading
  EXPECT_NEAR(volume(*inward), 0.1 * 0.1 * 0.1 / 6.0, 1e-9);
  auto missing = load_obj(dir / "absent.obj");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("absent.obj"), std::string::npos);
  auto bad = load_obj(dir / "bad.obj");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("bad.obj"), std::string::npos) << bad.error().message;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace arkiosk::render
