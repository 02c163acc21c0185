// The scenes' tracker rigs against their trajectories: the camera, riding on the camera
// receiver of the rig's trajectory, starts at the scene's camera pose. The rig is
// written by hil/scenes/make_scenes.py (Python quaternions); this composes it again
// with the C++ transforms and trajectory player the emulator uses.
#include <filesystem>

#include <gtest/gtest.h>

#include "arkiosk/hil/trajectory.hpp"
#include "arkiosk/hil_camera/emulated_camera.hpp"
#include "arkiosk/render/scene.hpp"

namespace arkiosk::hil {
namespace {

TEST(Rig, TheCameraOnItsReceiverStartsAtTheScenesCameraPose) {
  for (const char* name : {"table", "doorway", "wall"}) {
    auto scene = render::load_scene(std::filesystem::path(ARKIOSK_SCENES_DIR) / (std::string(name) + ".json"));
    ASSERT_TRUE(scene) << scene.error().message;
    ASSERT_TRUE(scene->rig) << name;
    auto trajectory = load_trajectory(scene->rig->trajectory);
    ASSERT_TRUE(trajectory) << trajectory.error().message;
    const Transform at_start = camera_on_rig(*scene->rig, trajectory->at(0.0).camera);
    // The files hold 6 decimals, so a few micrometres and microradians.
    EXPECT_LT((at_start.translation() - scene->T_world_camera.translation()).norm(), 1e-5) << name;
    EXPECT_LT(angle_between(Quat(at_start.linear()), Quat(scene->T_world_camera.linear())), 1e-5) << name;
    // And the receiver is not the camera: without the hand-eye offset it is centimetres off.
    const Transform without = scene->rig->T_world_tracker * trajectory->at(0.0).camera;
    EXPECT_GT((without.translation() - scene->T_world_camera.translation()).norm(), 0.02) << name;
  }
}

}  // namespace
}  // namespace arkiosk::hil
