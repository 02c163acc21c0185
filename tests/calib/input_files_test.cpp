// The calibration verbs' input files and stored documents: good files load with their
// units, and every kind of bad line is refused with the file, the line and the reason.
#include "arkiosk/calib/input_files.hpp"

#include <cmath>

#include <gtest/gtest.h>
#include <unistd.h>

#include "arkiosk/calib/stored.hpp"

namespace arkiosk::calib {
namespace {

std::string error_of(const auto& result) { return result ? std::string("(no error)") : result.error().message; }

TEST(InputFiles, PointsWithPixelsReadTheRowThenTheColumn) {
  const auto r = parse_point_pixels("# x y z row col\n0.1 0.2 0.3 240 320\n\n1,2,3, 10.5, 20.25 # c\n", "pts");
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_EQ(r->size(), 2u);
  EXPECT_EQ((*r)[0].point, Vec3(0.1, 0.2, 0.3));
  EXPECT_EQ((*r)[0].pixel, Vec2(320, 240));  // (u, v) = (column, row)
  EXPECT_EQ((*r)[1].pixel, Vec2(20.25, 10.5));
  const auto mm = parse_points("100 200 300\n", "p", *metres_per_unit("mm"));
  ASSERT_TRUE(mm);
  EXPECT_TRUE((*mm)[0].isApprox(Vec3(0.1, 0.2, 0.3)));
}

TEST(InputFiles, MalformedLinesNameTheFileAndLine) {
  EXPECT_EQ(error_of(parse_point_pixels("1 2 3 4 5\n1 2 3 4\n", "pts.txt")),
            "pts.txt:2: expected 5 numbers (x y z row col), found 4");
  EXPECT_EQ(error_of(parse_points("1 2 3\n\n1 2 x\n", "p.txt")), "p.txt:3: 'x' is not a number (expected x y z)");
  EXPECT_EQ(error_of(parse_points("1 2 nan\n", "p.txt")), "p.txt:1: 'nan' is not a finite number");
  EXPECT_EQ(error_of(parse_points("1 2 inf\n", "p.txt")), "p.txt:1: 'inf' is not a finite number");
  EXPECT_EQ(error_of(parse_points("1 2 1e999\n", "p.txt")), "p.txt:1: '1e999' is not a number (expected x y z)");
  EXPECT_EQ(error_of(parse_points("# only a comment\n", "p.txt")),
            "p.txt: holds no data lines (expected lines of x y z)");
  EXPECT_EQ(error_of(parse_poses("1 2 3 0 0 0 1\n1 2 3 0 0 0 2\n", "poses.txt")),
            "poses.txt:2: the quaternion (qx qy qz qw) has length 2, not 1; is a column missing or "
            "out of order?");
  EXPECT_EQ(error_of(parse_points("1 2 +-5\n", "p.txt")), "p.txt:1: '+-5' is not a number (expected x y z)");
  EXPECT_TRUE(parse_points("+1 2 -5\n", "p.txt"));
  EXPECT_FALSE(metres_per_unit("cm"));
}

TEST(InputFiles, PosesReadTheScalarLast) {
  const auto r = parse_poses("10 20 30 0 0 0.7071067811865476 0.7071067811865476\n", "p", 1e-3);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_TRUE((*r)[0].translation().isApprox(Vec3(0.01, 0.02, 0.03)));
  EXPECT_TRUE(((*r)[0].linear() * Vec3::UnitX()).isApprox(Vec3::UnitY(), 1e-12));  // 90 deg about z
}

TEST(InputFiles, IntrinsicsRoundTripThroughTheirJson) {
  Intrinsics k;
  k.fx = 536.1;
  k.fy = 536.0;
  k.cx = 342.4;
  k.cy = 235.5;
  k.distortion = {-0.27, -0.04, 0.0018, -0.0003, 0.24};
  const auto back = parse_intrinsics(intrinsics_json(k, {640, 480}).dump(), "k.json");
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->intrinsics.fx, k.fx);
  EXPECT_EQ(back->intrinsics.cy, k.cy);
  EXPECT_EQ(back->intrinsics.distortion.k3, k.distortion.k3);
  EXPECT_EQ(back->size.width, 640);
  EXPECT_EQ(error_of(parse_intrinsics("{\"fx\": 1}", "k.json")), "k.json: intrinsics need the number 'fy'");
  EXPECT_EQ(error_of(parse_intrinsics("{", "k.json")), "k.json: not valid JSON");
  EXPECT_NE(error_of(parse_intrinsics(R"({"fx":-1,"fy":1,"cx":0,"cy":0,"width":4,"height":4})", "k.json"))
                .find("must be positive"),
            std::string::npos);
}

TEST(StoredCalibration, TransformsAndTheCameraSurviveTheStore) {
  const auto dir = std::filesystem::temp_directory_path() / ("arkiosk-stored-" + std::to_string(::getpid()));
  auto store = StateStore::open(dir);
  ASSERT_TRUE(store) << store.error().message;
  const Transform T = make_transform(rotation_from_rotvec(Vec3(0.1, -0.2, 0.3)), Vec3(1, 2, 3));
  ASSERT_TRUE(store->save(kTrackerToWorldState, transform_document("tracker_to_world", T, {{"fre_m", 0.001}})));
  const auto back = load_transform(*store, kTrackerToWorldState);
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_TRUE(back->matrix().isApprox(T.matrix(), 1e-12));
  EXPECT_EQ(transform_json(T)["rotation_deg"].get<double>(), Vec3(0.1, -0.2, 0.3).norm() * 180 / M_PI);

  CameraCalibration c;
  c.intrinsics.fx = c.intrinsics.fy = 500;
  c.intrinsics.cx = 320;
  c.intrinsics.cy = 240;
  c.size = {640, 480};
  c.stddev.fx = std::nan("");  // not determined: stored as null, still loads
  ASSERT_TRUE(store->save(kCameraState, camera_document(c)));
  const auto cam = load_camera(*store);
  ASSERT_TRUE(cam) << cam.error().message;
  EXPECT_EQ(cam->intrinsics.fx, 500);
  EXPECT_EQ(cam->size.height, 480);
  EXPECT_FALSE(load_pointer_tip(*store));  // not calibrated yet
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace arkiosk::calib
