// The appliance's calibration at start: what the store holds, used; what it lacks or
// cannot read, taken from the scene and said so; never a reason not to come up.
#include "arkiosk/field/field.hpp"

#include <filesystem>
#include <fstream>
#include <unistd.h>

#include <gtest/gtest.h>

#include "arkiosk/calib/stored.hpp"

namespace arkiosk::field {
namespace {

namespace fs = std::filesystem;

class CalibrationStateTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("arkiosk-calstate-" + std::to_string(::getpid()) + "-" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    auto store = StateStore::open(dir_);
    ASSERT_TRUE(store) << store.error().message;
    store_.emplace(std::move(*store));
    auto scene = render::load_named_scene(ARKIOSK_SCENES_DIR "/table.json");
    ASSERT_TRUE(scene) << scene.error().message;
    scene_ = std::move(*scene);
    ASSERT_TRUE(scene_.rig);
  }
  void TearDown() override { fs::remove_all(dir_); }
  bool noted(const CalibrationState& c, const std::string& text) const {
    for (const auto& n : c.notes)
      if (n.find(text) != std::string::npos) return true;
    return false;
  }
  fs::path dir_;
  std::optional<StateStore> store_;
  render::Scene scene_;
};

TEST_F(CalibrationStateTest, AnEmptyStoreGivesTheScenesValuesAndSaysNothingIsCalibrated) {
  const CalibrationState c = restore_calibration(*store_, scene_, scene_.size, 60.0, "table");
  EXPECT_EQ(c.intrinsics.fx, scene_.intrinsics.fx);
  EXPECT_EQ(c.intrinsics.cy, scene_.intrinsics.cy);
  EXPECT_TRUE(c.T_world_tracker.isApprox(scene_.rig->T_world_tracker));
  ASSERT_TRUE(c.T_rcv_camera);
  EXPECT_TRUE(c.T_rcv_camera->isApprox(scene_.rig->T_rcv_camera));
  EXPECT_FALSE(c.tip_in_receiver);
  ASSERT_EQ(c.T_world_real.size(), scene_.real.size());
  for (std::size_t i = 0; i < scene_.real.size(); ++i) EXPECT_TRUE(c.T_world_real[i].isApprox(scene_.real[i].T_world_object));
  EXPECT_FALSE(c.all_stored);
  EXPECT_TRUE(noted(c, "pointer: not calibrated; manipulation off"));
  EXPECT_TRUE(noted(c, "camera: not calibrated; using the scene's camera"));
}

TEST_F(CalibrationStateTest, ACameraOfAnotherSizeIsNominalAndTheStoredOneForAnotherSizeIsNotUsed) {
  const ImageSize vga{640, 480};
  calib::CameraCalibration cal;
  cal.intrinsics.fx = cal.intrinsics.fy = 1000;
  cal.intrinsics.cx = 900;
  cal.intrinsics.cy = 500;
  cal.size = {1920, 1080};
  ASSERT_TRUE(store_->save(calib::kCameraState, calib::camera_document(cal)));
  const CalibrationState c = restore_calibration(*store_, scene_, vga, 90.0, "table");
  // 90 degrees across 640 px: fx = 320 / tan(45 deg) = 320.
  EXPECT_NEAR(c.intrinsics.fx, 320.0, 1e-9);
  EXPECT_NEAR(c.intrinsics.cx, 319.5, 1e-12);
  EXPECT_TRUE(noted(c, "stored for 1920x1080, not 640x480; using nominal intrinsics"));
}

TEST_F(CalibrationStateTest, WhatTheStoreHoldsIsUsedAndTheRegistrationMovesTheObjectItNames) {
  calib::CameraCalibration cal;
  cal.intrinsics = scene_.intrinsics;
  cal.intrinsics.fx += 7.5;
  cal.size = scene_.size;
  ASSERT_TRUE(store_->save(calib::kCameraState, calib::camera_document(cal)));
  const Transform T_world_tracker = make_transform(rotation_from_rotvec(Vec3(0.1, 0.2, 0.3)), Vec3(1, 2, 3));
  const Transform T_rcv_camera = make_transform(rotation_from_rotvec(Vec3(0, 0.05, 0)), Vec3(0.01, 0.02, 0.03));
  const Transform T_world_table = make_transform(rotation_from_rotvec(Vec3(0, 0, 0.02)), Vec3(0.5, 0.01, 0));
  ASSERT_TRUE(store_->save(calib::kTrackerToWorldState, calib::transform_document("tracker_to_world", T_world_tracker, {})));
  ASSERT_TRUE(store_->save(calib::kCameraMountState, calib::transform_document("camera_mount", T_rcv_camera, {})));
  ASSERT_TRUE(store_->save(calib::kObjectState, calib::transform_document("object_registration", T_world_table,
                                                                          {{"object", "table"}})));
  calib::PivotResult pivot;
  pivot.tip_in_receiver = Vec3(0.012, -0.008, 0.158);
  ASSERT_TRUE(store_->save(calib::kPointerState, calib::pointer_document(pivot)));

  // world.object names the floor, but the stored registration says it is the table's.
  const CalibrationState c = restore_calibration(*store_, scene_, scene_.size, 60.0, "floor");
  EXPECT_NEAR(c.intrinsics.fx, scene_.intrinsics.fx + 7.5, 1e-9);
  EXPECT_TRUE(c.T_world_tracker.isApprox(T_world_tracker, 1e-9));
  ASSERT_TRUE(c.T_rcv_camera);
  EXPECT_TRUE(c.T_rcv_camera->isApprox(T_rcv_camera, 1e-9));
  ASSERT_TRUE(c.tip_in_receiver);
  EXPECT_NEAR((*c.tip_in_receiver - pivot.tip_in_receiver).norm(), 0.0, 1e-12);
  for (std::size_t i = 0; i < scene_.real.size(); ++i) {
    const Transform want = scene_.real[i].name == "table" ? T_world_table : scene_.real[i].T_world_object;
    EXPECT_TRUE(c.T_world_real[i].isApprox(want, 1e-9)) << scene_.real[i].name;
  }
  EXPECT_TRUE(c.all_stored);
  EXPECT_TRUE(noted(c, "table: registered (stored)"));
}

TEST_F(CalibrationStateTest, AnUnreadableDocumentIsNamedAndTheRestStillComesUp) {
  std::ofstream(store_->path_of(calib::kPointerState)) << "{ this is not json";
  ASSERT_TRUE(store_->save(calib::kObjectState, calib::transform_document("object_registration", Transform::Identity(),
                                                                          {{"object", "sofa"}})));
  const CalibrationState c = restore_calibration(*store_, scene_, scene_.size, 60.0, "table");
  EXPECT_FALSE(c.tip_in_receiver);
  // It was set aside, and there was no earlier version: the pointer is not calibrated.
  ASSERT_EQ(c.incidents.size(), 1u);
  EXPECT_NE(c.incidents[0].log.find("pointer.json was unusable ("), std::string::npos) << c.incidents[0].log;
  EXPECT_EQ(c.incidents[0].screen, "pointer.json was unusable: set aside, no good version to use");
  EXPECT_TRUE(noted(c, "pointer: not calibrated"));
  EXPECT_TRUE(noted(c, "stored for 'sofa', which the scene does not have"));
  for (std::size_t i = 0; i < scene_.real.size(); ++i) EXPECT_TRUE(c.T_world_real[i].isApprox(scene_.real[i].T_world_object));
}

TEST_F(CalibrationStateTest, ATruncatedDocumentIsSetAsideAndTheLastGoodOneUsed) {
  calib::PivotResult first, second;
  first.tip_in_receiver = Vec3(0.012, -0.008, 0.158);
  second.tip_in_receiver = Vec3(0.0, 0.0, 0.150);
  ASSERT_TRUE(store_->save(calib::kPointerState, calib::pointer_document(first)));
  ASSERT_TRUE(store_->save(calib::kPointerState, calib::pointer_document(second)));
  // Half of the newest document, as a filesystem that lost its data might leave it.
  const fs::path path = store_->path_of(calib::kPointerState);
  fs::resize_file(path, fs::file_size(path) / 2);

  const CalibrationState c = restore_calibration(*store_, scene_, scene_.size, 60.0, "table");
  ASSERT_TRUE(c.tip_in_receiver);
  EXPECT_NEAR((*c.tip_in_receiver - first.tip_in_receiver).norm(), 0.0, 1e-12) << "the last good tip";
  ASSERT_EQ(c.incidents.size(), 1u);
  EXPECT_EQ(c.incidents[0].screen, "pointer.json was unusable: set aside, its last good version in use");
  EXPECT_NE(c.incidents[0].log.find("the last good version, saved "), std::string::npos) << c.incidents[0].log;
  EXPECT_TRUE(noted(c, "pointer: stored (tip 158.7 mm"));
}

TEST_F(CalibrationStateTest, ADocumentWithBadPermissionsIsRefusedButLeftWhereItIs) {
  calib::PivotResult pivot;
  pivot.tip_in_receiver = Vec3(0.0, 0.0, 0.150);
  ASSERT_TRUE(store_->save(calib::kPointerState, calib::pointer_document(pivot)));
  fs::permissions(store_->path_of(calib::kPointerState), fs::perms::others_write, fs::perm_options::add);
  const CalibrationState c = restore_calibration(*store_, scene_, scene_.size, 60.0, "table");
  EXPECT_FALSE(c.tip_in_receiver);
  EXPECT_TRUE(c.incidents.empty());
  EXPECT_TRUE(noted(c, "is writable by every user"));
  EXPECT_TRUE(fs::exists(store_->path_of(calib::kPointerState)));
}

}  // namespace
}  // namespace arkiosk::field
