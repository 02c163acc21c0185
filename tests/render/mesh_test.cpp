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

TEST(Mesh, ObjFilesLoadInTheirUnitsAndBadOnesAreNamed) {
  const auto dir = std::filesystem::temp_directory_path() / ("arkiosk-obj-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  {
    std::ofstream f(dir / "tetra.obj");
    f << "# a tetrahedron, millimetres\nv 0 0 0\nv 100 0 0\nv 0 100 0\nv 0 0 100\n"
         "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
    std::ofstream g(dir / "bad.obj");
    g << "v 0 0 0\nf 1 2 3\n";
  }
  const auto m = load_obj(dir / "tetra.obj", 1e-3);
  ASSERT_TRUE(m) << m.error().message;
  EXPECT_EQ(m->triangles(), 4u);
  EXPECT_NEAR(volume(*m), 0.1 * 0.1 * 0.1 / 6.0, 1e-9);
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
