// The target camera's view script (arkiosk-emulate --target-camera): the file
// make_scenes.py writes loads with its pinhole and views, the board's pose steps from
// view to view on the script's clock, and every kind of bad input is refused with a
// message that names the file, the key and what was wrong.
#include "arkiosk/hil_camera/target_views.hpp"

#include <string>

#include <gtest/gtest.h>

namespace arkiosk::hil {
namespace {

TEST(TargetViews, TheCameraFlowsScriptLoads) {
  auto views = load_target_views(std::string(ARKIOSK_TRAJECTORY_DIR) + "/target-views.json");
  ASSERT_TRUE(views) << views.error().message;
  // make_scenes.py's truth: a 640x480 pinhole, fx 600, fy 598, cx 326, cy 238; ten
  // views 3 s apart from 8 s, then the board out of view.
  EXPECT_EQ(views->camera.size.width, 640);
  EXPECT_EQ(views->camera.size.height, 480);
  EXPECT_DOUBLE_EQ(views->camera.intrinsics.fx, 600.0);
  EXPECT_DOUBLE_EQ(views->camera.intrinsics.cy, 238.0);
  ASSERT_EQ(views->views.size(), 11u);
  EXPECT_FALSE(views->at(7.9)) << "before the first view the board is out of view";
  ASSERT_TRUE(views->at(8.0));
  ASSERT_TRUE(views->at(10.9));
  EXPECT_TRUE(views->at(8.0)->isApprox(*views->at(10.9)));
  ASSERT_TRUE(views->at(11.0));
  EXPECT_FALSE(views->at(11.0)->isApprox(*views->at(10.9))) << "the next view is another pose";
  EXPECT_FALSE(views->at(1e6)) << "after the last view the board is out of view";
}

TEST(TargetViews, BadInputIsNamed) {
  const std::string camera = R"("camera": {"fx": 600, "fy": 598, "cx": 326, "cy": 238, "width": 640, "height": 480})";
  const std::string pose = R"({"translation_m": [0, 0, 0.5], "quaternion_wxyz": [1, 0, 0, 0]})";
  const std::string head = R"({"format": "arkiosk-target-views", "version": 1, )";
  auto expect = [](const std::string& text, const std::string& part) {
    auto v = parse_target_views(text, "views.json");
    ASSERT_FALSE(v) << text;
    EXPECT_NE(v.error().message.find("views.json"), std::string::npos) << v.error().message;
    EXPECT_NE(v.error().message.find(part), std::string::npos) << v.error().message;
  };
  expect("not json", "not an arkiosk-target-views file");
  expect(R"({"format": "arkiosk-trajectory", "version": 1})", "not an arkiosk-target-views file");
  expect(R"({"format": "arkiosk-target-views", "version": 2})", "version must be 1");
  expect(head + R"("views": [])" + "}", "camera: is missing");
  expect(head + R"("camera": {"fx": 600, "fy": "598", "cx": 326, "cy": 238, "width": 640, "height": 480}})",
         "camera.fy: expected a finite number");
  expect(head + R"("camera": {"fx": 600, "fy": 598, "cx": 326, "cy": 238, "width": 640.5, "height": 480}})",
         "width and height must be whole pixels");
  expect(head + camera + R"(, "board": {"columns": 1, "rows": 6, "square_m": 0.025}})", "columns and rows");
  expect(head + camera + R"(, "views": []})", "views: expected a non-empty list");
  expect(head + camera + R"(, "views": [3]})", "views[0]: expected an object");
  expect(head + camera + R"(, "views": [{"from_s": 3, "T_camera_target": )" + pose + R"(}, {"from_s": 3, "out_of_view": true}]})",
         "views[1].from_s: must be 0 or more and later than the view before");
  expect(head + camera + R"(, "views": [{"from_s": -1, "out_of_view": true}]})", "views[0].from_s");
  expect(head + camera + R"(, "views": [{"from_s": 3, "out_of_view": "yes"}]})", "views[0].out_of_view: expected true or false");
  expect(head + camera + R"(, "views": [{"from_s": 3}]})", "views[0]: T_camera_target (or \"out_of_view\": true) is missing");
  expect(head + camera + R"(, "views": [{"from_s": 3, "T_camera_target": {"translation_m": [0, 0, -0.5], "quaternion_wxyz": [1, 0, 0, 0]}}]})",
         "views[0].T_camera_target: the board must be in front of the camera");
  auto missing = load_target_views("/nonexistent/views.json");
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().code, Errc::io);
  EXPECT_NE(missing.error().message.find("/nonexistent/views.json"), std::string::npos);
}

}  // namespace
}  // namespace arkiosk::hil
