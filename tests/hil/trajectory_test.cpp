// Trajectory files: the shipped ones load, a pivot keeps its tip on the pivot point,
// keyframes interpolate, and every kind of bad file is refused naming the key.
#include "arkiosk/hil/trajectory.hpp"

#include <cmath>

#include <gtest/gtest.h>

namespace arkiosk::hil {
namespace {

const std::string kDir = ARKIOSK_TRAJECTORY_DIR;

TEST(Trajectory, TheShippedFilesLoad) {
  for (const char* name : {"pivot-calibration.json", "carry-object.json"}) {
    const auto t = load_trajectory(kDir + "/" + name);
    EXPECT_TRUE(t) << name << ": " << t.error().message;
  }
}

TEST(Trajectory, APivotKeepsTheTipOnThePivotPointAndSwings) {
  auto t = load_trajectory(kDir + "/pivot-calibration.json");
  ASSERT_TRUE(t);
  t->pointer.noise_m = t->pointer.noise_rad = 0;
  double widest = 0;
  for (double s = 0; s < 8; s += 0.01) {
    const Transform T = t->at(s).pointer;
    EXPECT_LT((T * t->pointer.tip_offset - t->pointer.tip).norm(), 1e-12) << s;
    widest = std::max(widest, Eigen::AngleAxisd(T.linear()).angle());
  }
  EXPECT_GT(widest, 0.5);  // well over the 15 degrees pivot calibration needs
}

TEST(Trajectory, PivotNoiseIsReproducibleAndOfTheStatedSize) {
  const auto t = load_trajectory(kDir + "/pivot-calibration.json");
  ASSERT_TRUE(t);
  double sum2 = 0;
  int n = 0;
  for (double s = 0; s < 4; s += 0.001, ++n) {
    const Transform a = t->at(s).pointer, b = t->at(s).pointer;
    ASSERT_TRUE(a.isApprox(b, 0));  // the same time gives the same noise
    sum2 += (a * t->pointer.tip_offset - t->pointer.tip).squaredNorm();
  }
  // 0.2 mm per axis plus 0.05 degrees at 15 cm: about 0.4 mm RMS in 3-D.
  const double rms = std::sqrt(sum2 / n);
  EXPECT_GT(rms, 0.2e-3);
  EXPECT_LT(rms, 0.6e-3);
}

TEST(Trajectory, KeyframesInterpolate) {
  const auto t = load_trajectory(kDir + "/carry-object.json");
  ASSERT_TRUE(t);
  EXPECT_TRUE(t->at(1.0).object.translation().isApprox(Vec3(0.2, -0.1, 1.0), 1e-12));
  EXPECT_TRUE(t->at(-5).object.translation().isApprox(Vec3(0.2, 0.0, 1.0), 1e-12));
  EXPECT_TRUE(t->at(60).object.translation().isApprox(Vec3(-0.2, 0.0, 1.1), 1e-12));
  const double half_turn = Eigen::AngleAxisd(t->at(3.0).object.linear()).angle();
  EXPECT_NEAR(half_turn, std::numbers::pi / 4, 1e-3);  // halfway to 90 degrees
  EXPECT_TRUE(t->at(3.0).pointer_button);
}

TEST(Trajectory, BadFilesNameWhatIsWrong) {
  const auto error = [](const std::string& text) {
    const auto t = parse_trajectory(text, "bad.json");
    return t ? std::string() : t.error().message;
  };
  const std::string head = R"({"format": "arkiosk-trajectory", "version": 1, )";
  const std::string still = R"({"type": "static", "position": [0, 0, 0]})";
  EXPECT_NE(error("[1]").find("not a JSON object"), std::string::npos);
  EXPECT_NE(error(R"({"format": "x", "version": 1})").find("\"format\" must be"), std::string::npos);
  EXPECT_NE(error(R"({"format": "arkiosk-trajectory", "version": 2})").find("version 2 is not supported"),
            std::string::npos);
  EXPECT_NE(error(head + R"("camera": )" + still + R"(, "object": )" + still + "}")
                .find("pointer: is missing"),
            std::string::npos);
  EXPECT_NE(error(head + R"("camera": {"type": "spin"}, "object": )" + still + R"(, "pointer": )" + still + "}")
                .find("camera.type: 'spin' is not one of static, keyframes, pivot"),
            std::string::npos);
  EXPECT_NE(error(head + R"("camera": {"type": "static", "position": [0, 0]}, "object": )" + still +
                  R"(, "pointer": )" + still + "}")
                .find("camera.position: expected [x, y, z]"),
            std::string::npos);
  EXPECT_NE(error(head + R"("camera": {"type": "keyframes", "keys": [{"t": 1, "position": [0,0,0]}, {"t": 1, "position": [0,0,0]}]}, "object": )" +
                  still + R"(, "pointer": )" + still + "}")
                .find("camera.keys[1].t: keyframe times must increase"),
            std::string::npos);
  EXPECT_NE(error(head + R"("camera": )" + still + R"(, "object": )" + still + R"(, "pointer": )" + still +
                  R"(, "speed": 3})")
                .find("unknown key 'speed'"),
            std::string::npos);
}

}  // namespace
}  // namespace arkiosk::hil
