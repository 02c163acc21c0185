// glTF 2.0 models: geometry with known answers (a box under a node hierarchy, written by
// the test) against the ray cast, as the OBJ and box tests do; the PBR shading against
// the spec's formulas at points where they reduce to numbers; and every glTF file in
// Debian's assimp-testmodels, each drawn or refused with a message naming what is wrong.
#include "arkiosk/render/gltf.hpp"

#include <GLES3/gl3.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <thread>

#include <gtest/gtest.h>

#include "arkiosk/render/compositor.hpp"
#include "gltf_truth.hpp"
#include "render_truth.hpp"

namespace arkiosk::render {
namespace {

using namespace test;
namespace fs = std::filesystem;

// The files this process writes, in a folder of its own that goes when it ends.
fs::path temp_dir() {
  struct Folder {
    fs::path path = fs::temp_directory_path() / ("arkiosk-gltf-" + std::to_string(::getpid()));
    Folder() { fs::create_directories(path); }
    ~Folder() {
      std::error_code ec;
      fs::remove_all(path, ec);
    }
  };
  static const Folder folder;
  return folder.path;
}

// The hierarchy's pose of the box: anything but the identity, so a loader that skipped
// the node transforms would put the box elsewhere.
const Transform kParent = make_transform(rotation_from_rotvec(Vec3(0.3, -0.5, 0.8)), Vec3(0.2, -0.1, 0.4));

GltfModel load_box(const GltfBox& box, const std::string& name) {
  auto m = load_gltf(write_gltf(temp_dir() / name, gltf_box(box)));
  EXPECT_TRUE(m) << m.error().message;
  return m ? std::move(*m) : GltfModel{};
}

TEST(Gltf, TheNodeHierarchyPlacesTheBoxInMetres) {
  const Vec3 size(0.35, 0.3, 0.25);
  const GltfModel m = load_box({size, kParent, {}}, "box.gltf");
  ASSERT_EQ(m.mesh.triangles(), 12u);
  EXPECT_TRUE(m.mesh.closed);
  ASSERT_EQ(m.look.parts.size(), 1u);
  EXPECT_EQ(m.look.uv.size(), m.mesh.positions.size());
  for (std::size_t i = 0; i < m.mesh.positions.size(); ++i) {
    const Vec3 p = kParent.inverse() * m.mesh.positions[i].cast<double>();
    EXPECT_NEAR(p.cwiseAbs().cwiseQuotient(0.5 * size).maxCoeff(), 1.0, 1e-5) << "vertex " << i << " is off the box";
    // The normal points out of the face the vertex lies on.
    const Vec3 n = kParent.linear().transpose() * m.mesh.normals[i].cast<double>();
    EXPECT_GT(n.dot(p.cwiseQuotient(0.5 * size)), 0.99);
  }
}

TEST(Gltf, AMirroringNodeKeepsTheBoxRightSideOut) {
  GltfBox box{Vec3(-0.2, 0.2, 0.2), Transform::Identity(), {}};  // scale -x: the winding must flip
  const GltfModel m = load_box(box, "mirrored.gltf");
  EXPECT_TRUE(m.mesh.closed) << "is_closed needs outward winding (positive volume)";
}

TEST_F(Render, GltfModelsOccludeAndAreOccludedAsTheRayCastSays) {
  const ImageSize size{640, 480};
  auto c = compositor(size);
  ASSERT_TRUE(c);
  // Both boxes from glTF: the real one depth-only, the virtual one drawn with its look.
  const GltfModel real = load_box({kReal.size, kParent, {}}, "real.gltf");
  const GltfModel virt = load_box({kVirtual.size, kParent, {{"pbrMetallicRoughness", {{"baseColorFactor", {1, 1, 1, 1}}}}}}, "virtual.gltf");
  const std::size_t real_mesh = c->add_mesh(real.mesh), virtual_mesh = c->add_mesh(virt.mesh, &virt.look);
  Frame f;
  f.mode = OutputMode::alpha_key;
  f.occlusion = Occlusion::model;
  f.real = {{real_mesh, kReal.T_camera_box * kParent.inverse(), Vec3::Ones()}};
  f.virtual_objects = {{virtual_mesh, kVirtual.T_camera_box * kParent.inverse(), Vec3::Ones()}};
  ASSERT_TRUE(c->render(f));
  const std::vector<std::uint8_t> rgba = c->read_rgba();
  std::vector<bool> covered(rgba.size() / 4);
  for (std::size_t i = 0; i < covered.size(); ++i) covered[i] = rgba[4 * i + 3] > 127;  // the key: PBR's coverage
  const Agreement a = compare(truth_mask(camera(size), size, {kReal}), covered, size);
  std::printf("glTF, model-based: %zu of %zu pixels agree (%.4f %%), %zu visible\n", a.agree, a.compared,
              100 * a.fraction(), a.visible);
  EXPECT_GE(a.fraction(), 0.999);
  EXPECT_GT(a.visible, 5000u);

  // The real glTF box's depth, read back, against the ray-cast depth.
  f.virtual_objects.clear();
  f.real_depth_everywhere = true;
  ASSERT_TRUE(c->render(f));
  const std::vector<float> z = c->read_camera_z();
  const DepthMap truth = ray_cast_depth(camera(size), size, kReal);
  const auto at = [&](int u, int v) { return truth.z_m[static_cast<std::size_t>(v * size.width + u)]; };
  double worst = 0;
  std::size_t compared = 0;
  for (int v = 1; v + 1 < size.height; ++v)
    for (int u = 1; u + 1 < size.width; ++u) {
      bool inside = true;  // away from the silhouette, where a pixel centre may fall either side
      for (int d = -1; d <= 1; ++d) inside &= at(u + d, v) > 0 && at(u, v + d) > 0;
      if (!inside) continue;
      worst = std::max(worst, std::abs(static_cast<double>(z[static_cast<std::size_t>(v * size.width + u)] - at(u, v))));
      ++compared;
    }
  std::printf("glTF depth: worst of %zu pixels %.3f mm from the ray cast\n", compared, 1e3 * worst);
  EXPECT_GT(compared, 10000u);
  EXPECT_LT(worst, 1e-3);
}

// --- shading at points where the formulas reduce to numbers -----------------------

double neutral(double c) {  // Khronos PBR Neutral for a grey (r = g = b)
  c -= c < 0.08 ? c - 6.25 * c * c : 0.04;
  return c;  // below the start of the shoulder (0.76), as every value used here
}
double to_srgb(double c) { return c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1 / 2.4) - 0.055; }
double from_srgb(double c) { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); }

// The grey at the principal point of a box face-on at 1.5 m, lit by `lighting` alone.
double centre_grey(Compositor& c, const GltfModel& m, const Lighting& lighting) {
  const std::size_t mesh = c.add_mesh(m.mesh, &m.look);
  Frame f;
  f.occlusion = Occlusion::none;
  f.lighting = lighting;
  f.virtual_objects = {{mesh, make_transform(Quat::Identity(), Vec3(0, 0, 1.5)), Vec3::Ones()}};
  EXPECT_TRUE(c.render(f));
  const std::vector<std::uint8_t> rgba = c.read_rgba();
  const ImageSize s = c.size();
  const Intrinsics k = camera(s);
  const std::size_t i = static_cast<std::size_t>(std::lround(k.cy - 0.5) * s.width + std::lround(k.cx - 0.5));
  return rgba[4 * i + 1] / 255.0;
}

Lighting dark() {
  Lighting l;
  l.light = Vec3::Zero();
  l.ambient = Vec3::Zero();
  return l;
}

TEST_F(Render, EmissiveLightIsToneMappedAndEncodedAsSrgb) {
  auto c = compositor({320, 240});
  ASSERT_TRUE(c);
  for (double e : {0.05, 0.2, 0.5}) {
    const GltfModel m = load_box({Vec3(0.4, 0.4, 0.1), Transform::Identity(),
                                  {{"emissiveFactor", {e, e, e}}, {"pbrMetallicRoughness", {{"baseColorFactor", {0, 0, 0, 1}}}}}},
                                 "emissive.gltf");
    EXPECT_NEAR(centre_grey(*c, m, dark()), to_srgb(neutral(e)), 1.5 / 255) << "emissive " << e;
  }
}

TEST_F(Render, EmissiveTexturesAreDecodedFromSrgb) {
  auto c = compositor({320, 240});
  ASSERT_TRUE(c);
  const fs::path dir = temp_dir();
  std::ofstream(dir / "grey.ppm", std::ios::binary) << "P6\n2 2\n255\n" << std::string(12, static_cast<char>(128));
  nlohmann::json doc = gltf_box({Vec3(0.4, 0.4, 0.1), Transform::Identity(),
                                 {{"emissiveFactor", {1, 1, 1}}, {"emissiveTexture", {{"index", 0}}},
                                  {"pbrMetallicRoughness", {{"baseColorFactor", {0, 0, 0, 1}}}}}});
  doc["images"] = {{{"uri", "grey.ppm"}}};
  doc["textures"] = {{{"source", 0}}};
  auto m = load_gltf(write_gltf(dir / "textured.gltf", doc));
  ASSERT_TRUE(m) << m.error().message;
  ASSERT_EQ(m->look.textures.size(), 1u);
  EXPECT_NEAR(centre_grey(*c, *m, dark()), to_srgb(neutral(from_srgb(128 / 255.0))), 1.5 / 255);
}

TEST_F(Render, ADirectLightFaceOnGivesTheBrdfsValue) {
  // Face-on (n = l = v), roughness 1, dielectric: D = 1/pi, V = 1/4, F = 0.04, so
  // L = ((1 - F) / pi + F D V) E = 0.97 E / pi for a white base.
  auto c = compositor({320, 240});
  ASSERT_TRUE(c);
  const double albedo = 0.5, E = 0.5;
  const GltfModel m = load_box({Vec3(0.4, 0.4, 0.1), Transform::Identity(),
                                {{"pbrMetallicRoughness", {{"baseColorFactor", {albedo, albedo, albedo, 1}}, {"metallicFactor", 0.0},
                                                           {"roughnessFactor", 1.0}}}}},
                               "lambert.gltf");
  Lighting l = dark();
  l.to_light_camera = Vec3(0, 0, -1);
  l.light = Vec3::Constant(E);
  const double expected = ((1 - 0.04) * albedo / M_PI + 0.04 / M_PI * 0.25) * E;
  EXPECT_NEAR(centre_grey(*c, m, l), to_srgb(neutral(expected)), 2.0 / 255);
}

TEST_F(Render, AMetalFaceOnShowsTheSpecularLobesPeak) {
  // Metallic 1, white, roughness 0.5, face-on: no diffuse; F = 1, alpha = 0.25,
  // D = 1 / (pi alpha^2), V = 1/4, so L = D V E. A distribution written with roughness
  // where alpha belongs, or a wrong Smith term, moves it far past the tolerance.
  auto c = compositor({320, 240});
  ASSERT_TRUE(c);
  const double E = 0.3, alpha = 0.25;
  const GltfModel m = load_box({Vec3(0.4, 0.4, 0.1), Transform::Identity(),
                                {{"pbrMetallicRoughness", {{"baseColorFactor", {1, 1, 1, 1}}, {"metallicFactor", 1.0},
                                                           {"roughnessFactor", 0.5}}}}},
                               "metal.gltf");
  Lighting l = dark();
  l.to_light_camera = Vec3(0, 0, -1);
  l.light = Vec3::Constant(E);
  const double expected = 1.0 / (M_PI * alpha * alpha) * 0.25 * E;
  EXPECT_NEAR(centre_grey(*c, m, l), to_srgb(neutral(expected)), 2.0 / 255) << "L = " << expected;
}

TEST_F(Render, AlphaModesMaskAndBlendAsTheSpecSays) {
  auto c = compositor({320, 240});
  ASSERT_TRUE(c);
  const auto alpha_at_centre = [&](const nlohmann::json& material) {
    const GltfModel m = load_box({Vec3(0.4, 0.4, 0.1), Transform::Identity(), material}, "alpha.gltf");
    const std::size_t mesh = c->add_mesh(m.mesh, &m.look);
    Frame f;
    f.mode = OutputMode::alpha_key;
    f.occlusion = Occlusion::none;
    f.virtual_objects = {{mesh, make_transform(Quat::Identity(), Vec3(0, 0, 1.5)), Vec3::Ones()}};
    EXPECT_TRUE(c->render(f));
    const auto rgba = c->read_rgba();
    return rgba[4 * (120 * 320 + 160) + 3] / 255.0;
  };
  const auto with_alpha = [](double a, const char* mode) {
    return nlohmann::json{{"alphaMode", mode}, {"pbrMetallicRoughness", {{"baseColorFactor", {1, 1, 1, a}}}}};
  };
  EXPECT_NEAR(alpha_at_centre(with_alpha(0.3, "OPAQUE")), 1.0, 1e-9);
  EXPECT_NEAR(alpha_at_centre(with_alpha(0.3, "MASK")), 0.0, 1e-9);  // below the cutoff (0.5): discarded
  EXPECT_NEAR(alpha_at_centre(with_alpha(0.7, "MASK")), 1.0, 1e-9);
  EXPECT_NEAR(alpha_at_centre(with_alpha(0.5, "BLEND")), 0.5, 1.0 / 255);  // one face: the back one is culled
}

// --- levels of detail -------------------------------------------------------------

// Whether the ray through pixel (u, v) meets a sphere of `radius` at `centre` (camera frame).
bool meets_sphere(const Intrinsics& k, int u, int v, const Vec3& centre, double radius) {
  const Vec3 d = Vec3((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0).normalized();
  const double along = d.dot(centre);
  return along > 0 && (centre - along * d).norm() < radius;
}

TEST_F(Render, ALargeModelGetsLevelsOfDetailThatStillDrawItsShape) {
  const ImageSize size{640, 480};
  auto c = compositor(size);
  ASSERT_TRUE(c);
  const double radius = 0.3;
  const Mesh sphere = make_sphere(radius, 160, 320);  // 102,400 triangles
  const nlohmann::json doc = gltf_of(sphere, Transform::Identity(), Vec3::Ones(), nullptr);
  auto m = load_gltf(write_gltf(temp_dir() / "sphere.gltf", doc));
  ASSERT_TRUE(m) << m.error().message;
  const std::size_t mesh = c->add_mesh(m->mesh, &m->look);
  const auto levels = c->levels_of_detail(mesh);
  ASSERT_GE(levels.size(), 3u);
  EXPECT_EQ(levels[0].triangles, 102400u);
  for (std::size_t i = 1; i < levels.size(); ++i) {
    std::printf("level %zu: %zu triangles, error %.3f mm\n", i, levels[i].triangles, 1e3 * levels[i].error_m);
    EXPECT_NEAR(static_cast<double>(levels[i].triangles), static_cast<double>(levels[i - 1].triangles) / 2.0,
                0.1 * static_cast<double>(levels[i - 1].triangles));
    EXPECT_GE(levels[i].error_m, levels[i - 1].error_m);
  }
  // Just far enough that the coarsest level's error is under 0.75 px at the bounds'
  // nearest point (as the compositor decides), and no nearer: the silhouette drawn from
  // that level is still the sphere's, as the ray cast draws it.
  const Eigen::Vector3f centre_of_bounds = bounds(m->mesh).center();
  double reach = 0;  // the mesh's bounding sphere about its bounds' centre, as the compositor's
  for (const Eigen::Vector3f& v : m->mesh.positions) reach = std::max(reach, static_cast<double>((v - centre_of_bounds).norm()));
  const double z = reach + levels.back().error_m * camera(size).fx / 0.74;
  const Vec3 centre(0.02, -0.01, z);
  Frame f;
  f.mode = OutputMode::alpha_key;
  f.occlusion = Occlusion::none;
  f.virtual_objects = {{mesh, make_transform(Quat::Identity(), centre), Vec3::Ones()}};
  ASSERT_TRUE(c->render(f));
  const auto rgba = c->read_rgba();
  std::vector<bool> truth(rgba.size() / 4), got(rgba.size() / 4);
  for (int v = 0; v < size.height; ++v)
    for (int u = 0; u < size.width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v * size.width + u);
      truth[i] = meets_sphere(camera(size), u, v, centre, radius);
      got[i] = rgba[4 * i + 3] > 127;
    }
  const Agreement a = compare(truth, got, size);
  std::printf("the coarsest level at %.2f m: %zu of %zu pixels agree with the sphere (%.4f %%), %zu inside\n", centre.z(),
              a.agree, a.compared, 100 * a.fraction(), a.visible);
  EXPECT_GE(a.fraction(), 0.999);
  EXPECT_GT(a.visible, 1000u);
}

TEST_F(Render, ALargePartsLevelsAreRefinedOnAWorkerToKeepTheirTopology) {
  auto c = compositor({320, 240});
  ASSERT_TRUE(c);
  const Mesh sphere = make_sphere(0.3, 230, 460);  // 211,600 triangles: over the sloppy simplifier's threshold
  const nlohmann::json doc = gltf_of(sphere, Transform::Identity(), Vec3::Ones(), nullptr);
  auto m = load_gltf(write_gltf(temp_dir() / "large-sphere.gltf", doc));
  ASSERT_TRUE(m) << m.error().message;
  const std::size_t mesh = c->add_mesh(m->mesh, &m->look);
  const auto fast = c->levels_of_detail(mesh);
  EXPECT_TRUE(c->levels_pending());
  // render() takes the worker's levels up when they are done.
  Frame f;
  f.mode = OutputMode::alpha_key;
  f.occlusion = Occlusion::none;
  f.virtual_objects = {{mesh, make_transform(Quat::Identity(), Vec3(0, 0, 2)), Vec3::Ones()}};
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::minutes(5);
  while (c->levels_pending() && std::chrono::steady_clock::now() < give_up) {
    ASSERT_TRUE(c->render(f));
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_FALSE(c->levels_pending());
  const auto refined = c->levels_of_detail(mesh);
  ASSERT_GE(fast.size(), 3u);
  ASSERT_GE(refined.size(), 3u);
  EXPECT_EQ(refined[0].triangles, 211600u);
  std::printf("level 1: sloppy %zu triangles, %.3f mm; keeping topology %zu triangles, %.4f mm\n", fast[1].triangles,
              1e3 * fast[1].error_m, refined[1].triangles, 1e3 * refined[1].error_m);
  // About the same count, far finer: the grid's cell against collapsed edges.
  EXPECT_NEAR(static_cast<double>(refined[1].triangles), static_cast<double>(fast[1].triangles), 0.1 * static_cast<double>(fast[1].triangles));
  EXPECT_LT(refined[1].error_m, 0.25 * fast[1].error_m);
  for (std::size_t i = 1; i < refined.size(); ++i) {
    EXPECT_NEAR(static_cast<double>(refined[i].triangles), static_cast<double>(refined[i - 1].triangles) / 2.0,
                0.1 * static_cast<double>(refined[i - 1].triangles));
    EXPECT_GE(refined[i].error_m, refined[i - 1].error_m);
  }
  // And the frame drawn from the new levels is still the sphere where it should be.
  ASSERT_TRUE(c->render(f));
  const auto rgba = c->read_rgba();
  std::size_t inside = 0, wrong = 0;
  for (int v = 0; v < 240; ++v)
    for (int u = 0; u < 320; ++u) {
      const std::size_t i = static_cast<std::size_t>(v * 320 + u);
      const bool truth = meets_sphere(camera({320, 240}), u, v, Vec3(0, 0, 2), 0.3);
      inside += truth;
      wrong += truth != (rgba[4 * i + 3] > 127);
    }
  std::printf("drawn from the refined levels: %zu of %zu sphere pixels, %zu pixels differ from the ray cast\n",
              inside - std::min(inside, wrong), inside, wrong);
  EXPECT_GT(inside, 1000u);
  EXPECT_LE(wrong, inside / 100);
}

// --- Debian's assimp-testmodels: every glTF file ----------------------------------

// What each file must give: "" draws; otherwise the start of the refusal's reason.
const std::map<std::string, std::string> kAssimpExpected = {
    {"glTF/BoxTextured-glTF/BoxTextured.gltf", "glTF version 1.0"},
    {"glTF/BoxTextured-glTF-Binary/BoxTextured.glb", "a glTF 1 binary"},
    {"glTF/BoxTextured-glTF-Embedded/BoxTextured.gltf", "glTF version 1.0"},
    {"glTF/BoxTextured-glTF-MaterialsCommon/BoxTextured.gltf", "glTF version 1.0"},
    {"glTF/CesiumMilkTruck/CesiumMilkTruck.gltf", "no asset.version"},
    {"glTF/IncorrectVertexArrays/Cube_v1.gltf", "glTF version 1.0"},
    {"glTF/TwoBoxes/TwoBoxes.gltf", "glTF version 1.0"},
    {"glTF2/2CylinderEngine-glTF-Binary/2CylinderEngine.glb", ""},
    {"glTF2/BoxBadNormals-glTF-Binary/BoxBadNormals.glb", "mesh 0 primitive 0 NORMAL 0 is not of unit length"},
    {"glTF2/BoxTexcoords-glTF/boxTexcoords.gltf", "material 0 'Material' metallicRoughnessTexture reads texture coordinate set 1"},
    {"glTF2/BoxTextured-glTF/BoxTextured.gltf", ""},
    {"glTF2/BoxTextured-glTF-Binary/BoxTextured.glb", ""},
    {"glTF2/BoxTextured-glTF-Embedded/BoxTextured.gltf", ""},
    {"glTF2/BoxTextured-glTF-pbrSpecularGlossiness/BoxTextured.gltf", ""},
    {"glTF2/BoxTextured-glTF-techniqueWebGL/BoxTextured.gltf", "requires the extension KHR_technique_webgl"},
    {"glTF2/BoxWithInfinites-glTF-Binary/BoxWithInfinites.glb", "mesh 0 primitive 0 POSITION (accessor 2) holds a value that is not finite"},
    {"glTF2/ClearCoat-glTF/ClearCoatTest.gltf", ""},
    {"glTF2/IncorrectVertexArrays/Cube.gltf", ""},
    {"glTF2/IndexOutOfRange/AllIndicesOutOfRange.gltf", "mesh 0 primitive 0 has an index out of range"},
    {"glTF2/IndexOutOfRange/IndexOutOfRange.gltf", "mesh 0 primitive 0 has an index out of range"},
    {"glTF2/MissingBin/BoxTextured.gltf", "File not found : BoxTextured0.bin"},
    {"glTF2/RecursiveNodes/RecursiveNodes.gltf", "node 0 is its own ancestor"},
    {"glTF2/SchemaFailures/sceneWrongType.gltf", "File not found : BoxTextured0.bin"},
    {"glTF2/TestNoRootNode/NoScene.gltf", "holds no triangles"},
    {"glTF2/TestNoRootNode/SceneWithoutNodes.gltf", "holds no triangles"},
    {"glTF2/cameras/Cameras.gltf", ""},
    {"glTF2/draco/2CylinderEngine.gltf", "requires the extension KHR_draco_mesh_compression"},
    {"glTF2/glTF-Sample-Models/AnimatedMorphCube-glTF/AnimatedMorphCube.gltf", "mesh 0 primitive 0 has morph targets"},
    {"glTF2/issue_3269/texcoord_crash.gltf", ""},
    {"glTF2/simple_skin/simple_skin.gltf", "uses skinning"},
    {"glTF2/textureTransform/TextureTransformTest.gltf", ""},
    {"glTF2/wrongTypes/badArray.gltf", "mesh 0 has no list of primitives"},
    {"glTF2/wrongTypes/badExtension.gltf", ""},
    {"glTF2/wrongTypes/badNumber.gltf", ""},
    {"glTF2/wrongTypes/badObject.gltf", ""},
    {"glTF2/wrongTypes/badString.gltf", ""},
    {"glTF2/wrongTypes/badUint.gltf", ""},
};

std::string expected_for(const std::string& relative) {
  if (auto it = kAssimpExpected.find(relative); it != kAssimpExpected.end()) return it->second;
  const std::string mode = "Mesh_PrimitiveMode_";
  if (const auto at = relative.find(mode); at != std::string::npos) {
    // The asset generator's modes: 0-3 and 7-10 are points and lines, the rest triangles.
    const int n = std::stoi(relative.substr(at + mode.size(), 2));
    return (n <= 3 || (n >= 7 && n <= 10)) ? "holds no triangles to draw; mesh 0 primitive 0:" : "";
  }
  return "(not in the table)";
}

TEST_F(Render, EveryGltfFileOfAssimpTestmodelsDrawsOrIsRefusedNamingWhy) {
  const fs::path root = "/usr/share/assimp/models";
  ASSERT_TRUE(fs::is_directory(root / "glTF2")) << "install the Debian package assimp-testmodels (scripts/setup does)";
  // The far plane out past the largest model (2CylinderEngine is in millimetres).
  auto created = Compositor::create(camera({160, 120}), {160, 120}, {0.1, 5000.0});
  ASSERT_TRUE(created) << created.error().message;
  const auto& c = *created;
  int drawn = 0, refused = 0;
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    const std::string ext = entry.path().extension().string();
    if (ext != ".gltf" && ext != ".glb") continue;
    const std::string relative = fs::relative(entry.path(), root).string();
    const std::string expected = expected_for(relative);
    auto m = load_gltf(entry.path());
    if (!expected.empty()) {
      ASSERT_FALSE(m) << relative << " should be refused: " << expected;
      EXPECT_EQ(m.error().message.rfind(entry.path().string() + ": ", 0), 0u) << m.error().message;
      EXPECT_NE(m.error().message.find(expected), std::string::npos) << relative << ": " << m.error().message;
      ++refused;
      continue;
    }
    ASSERT_TRUE(m) << relative << ": " << m.error().message;
    // Drawn in front of the camera, as big as it is, turned to show its front (glTF's +Z
    // faces the viewer; the camera looks along its own +Z): it covers pixels, and GL is content.
    const Eigen::AlignedBox3f b = bounds(m->mesh);
    const double radius = 0.5 * b.diagonal().norm();
    const Vec3 centre = b.center().cast<double>();
    Frame f;
    f.occlusion = Occlusion::none;
    f.mode = OutputMode::alpha_key;
    const Quat turn(Eigen::AngleAxisd(M_PI, Vec3::UnitY()));
    f.virtual_objects = {{c->add_mesh(m->mesh, &m->look), make_transform(turn, Vec3(0, 0, 3 * radius + 0.2) - (turn * centre)), Vec3::Ones()}};
    EXPECT_EQ(glGetError(), static_cast<GLenum>(GL_NO_ERROR)) << relative << ": uploading it";  // render() clears what came before
    ASSERT_TRUE(c->render(f)) << relative;
    const auto rgba = c->read_rgba();
    int covered = 0;
    for (std::size_t i = 3; i < rgba.size(); i += 4) covered += rgba[i] > 0;
    EXPECT_GT(covered, 20) << relative << " drew nothing; bounds " << b.min().transpose() << " to " << b.max().transpose();
    ++drawn;
  }
  std::printf("assimp-testmodels: %d glTF files drawn, %d refused naming why\n", drawn, refused);
  EXPECT_EQ(drawn + refused, 53);
}

}  // namespace
}  // namespace arkiosk::render
