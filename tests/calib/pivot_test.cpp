// Pivot calibration against real tracker recordings with published reference values
// (tests/data/pivot, from LSQRRecipes) and against exact synthetic poses.
#include "arkiosk/calib/pivot.hpp"

#include <fstream>
#include <random>
#include <sstream>

#include <gtest/gtest.h>

namespace arkiosk::calib {
namespace {

// One pose per line: x y z (mm) qx qy qz qw; p_tracker = R(q) p_receiver + t.
std::vector<Transform> load(const std::string& name) {
  std::ifstream in(std::string(ARKIOSK_TEST_DATA) + "/pivot/" + name);
  EXPECT_TRUE(in) << name;
  std::vector<Transform> poses;
  double x, y, z, qx, qy, qz, qw;
  while (in >> x >> y >> z >> qx >> qy >> qz >> qw)
    poses.push_back(make_transform(Quat(qw, qx, qy, qz).normalized(), Vec3(x, y, z) * 1e-3));
  return poses;
}

const Vec3 kTipMm(-17.7799, 1.1113, -156.8653);
const Vec3 kPivotMm(146.9014, -62.9689, -1042.1397);

TEST(PivotCalibration, MatchesTheReferenceOnRealData) {
  const auto poses = load("pivotCalibrationData.txt");
  ASSERT_EQ(poses.size(), 481u);
  const auto r = calibrate_pivot(poses);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->verdict, PivotVerdict::ok) << r->message;
  EXPECT_LT((r->tip_in_receiver * 1e3 - kTipMm).norm(), 1e-3);
  EXPECT_LT((r->pivot_in_tracker * 1e3 - kPivotMm).norm(), 1e-3);
  EXPECT_NEAR(r->rms_m * 1e3, 0.511, 0.001);
  EXPECT_NEAR(r->mean_m * 1e3, 0.449, 0.001);
  EXPECT_EQ(r->inliers, 481u);
  EXPECT_GT(r->spread_deg, 15.0);
}

TEST(PivotCalibration, OutliersDefeatPlainLeastSquaresAndTheVerdictSaysSo) {
  const auto poses = load("pivotCalibrationDataWithOutliers.txt");
  ASSERT_EQ(poses.size(), 480u);
  const auto r = calibrate_pivot(poses);
  ASSERT_TRUE(r);
  EXPECT_NEAR(r->mean_m * 1e3, 25.7, 0.1);  // the published wrong answer
  EXPECT_EQ(r->verdict, PivotVerdict::error_too_high);
  EXPECT_NE(r->message.find("error too high"), std::string::npos);
}

TEST(PivotCalibration, TheRobustModeRecoversTheCleanAnswer) {
  PivotOptions robust;
  robust.robust = true;
  const auto r = calibrate_pivot(load("pivotCalibrationDataWithOutliers.txt"), robust);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->verdict, PivotVerdict::ok) << r->message;
  std::printf("robust: %zu/%zu poses kept, tip %.3f mm and pivot %.3f mm from the clean answer\n",
              r->inliers, r->total, (r->tip_in_receiver * 1e3 - kTipMm).norm(),
              (r->pivot_in_tracker * 1e3 - kPivotMm).norm());
  EXPECT_GT(r->inliers, 300u);
  EXPECT_LT(r->inliers, 400u);
  // The data's README expects "about 0.3 mm" from the clean answer; measured 0.36/0.29.
  EXPECT_LT((r->tip_in_receiver * 1e3 - kTipMm).norm(), 0.5);
  EXPECT_LT((r->pivot_in_tracker * 1e3 - kPivotMm).norm(), 0.5);
}

TEST(PivotCalibration, ExactSyntheticPosesGiveTheExactTip) {
  // Column-vector convention: R_i t_tip + t_i = p_pivot for every pose.
  const Vec3 tip(0.01, -0.02, 0.15), pivot(0.3, 0.1, 0.9);
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  std::vector<Transform> poses;
  for (int i = 0; i < 50; ++i) {
    const Mat3 r = rotation_from_rotvec(Vec3(u(rng), u(rng), u(rng)));
    poses.push_back(make_transform(r, pivot - r * tip));
  }
  const auto r = calibrate_pivot(poses);
  ASSERT_TRUE(r);
  EXPECT_LT((r->tip_in_receiver - tip).norm(), 1e-12);
  EXPECT_LT((r->pivot_in_tracker - pivot).norm(), 1e-12);
  EXPECT_LT(r->rms_m, 1e-12);
}

TEST(PivotCalibration, QualityGatesGiveClearVerdicts) {
  const auto poses = load("pivotCalibrationData.txt");
  const auto few = calibrate_pivot(std::span(poses).first(5));
  ASSERT_TRUE(few);
  EXPECT_EQ(few->verdict, PivotVerdict::too_few_poses);
  EXPECT_NE(few->message.find("5 recorded, 10 needed"), std::string::npos);

  std::vector<Transform> still(20, poses.front());  // the pointer never turned
  const auto flat = calibrate_pivot(still);
  ASSERT_TRUE(flat);
  EXPECT_EQ(flat->verdict, PivotVerdict::not_enough_rotation);
  EXPECT_NE(flat->message.find("turned 0.0 degrees, 15 needed"), std::string::npos) << flat->message;
}

}  // namespace
}  // namespace arkiosk::calib
