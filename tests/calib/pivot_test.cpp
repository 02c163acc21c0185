// Pivot calibration against real tracker recordings with published reference values
// (tests/data/pivot, from LSQRRecipes) and against exact synthetic poses.
#include "arkiosk/calib/pivot.hpp"

#include <algorithm>
#include <cmath>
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
  EXPECT_EQ(r->outliers.size(), r->total - r->inliers);
  // The data's README expects "about 0.3 mm" from the clean answer. The rejection rule
  // before the high-breakdown fit (drop beyond 3 x RMS, repeat) kept 336 poses and came
  // within 0.356 mm (tip) and 0.292 mm (pivot): no farther now.
  EXPECT_LE((r->tip_in_receiver * 1e3 - kTipMm).norm(), 0.357);
  EXPECT_LE((r->pivot_in_tracker * 1e3 - kPivotMm).norm(), 0.293);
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

// A pivot recording with a known answer: the pointer swung about the pivot with
// orientations spread up to `spread_deg` around a base one, 0.25 mm of noise on each
// axis of each position, and a share `bad` of the poses moved by up to 40 mm on each
// axis (a tracker glitch, a slipping tip).
struct Recording {
  Vec3 tip, pivot;
  std::vector<Transform> poses;
  std::vector<bool> disturbed;
  std::vector<double> error_m;  // each pose's disturbance
};

Recording record(unsigned seed, double bad, std::size_t n = 400, double spread_deg = 40.0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.25e-3);
  Recording r;
  r.tip = Vec3(0.012 * u(rng), 0.012 * u(rng), 0.16 + 0.02 * u(rng));
  r.pivot = Vec3(0.3 * u(rng), 0.2 * u(rng), -1.0 + 0.1 * u(rng));
  const Mat3 base = rotation_from_rotvec(Vec3(u(rng), u(rng), u(rng)));
  std::vector<std::size_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = i;
  std::shuffle(order.begin(), order.end(), rng);
  r.disturbed.assign(n, false);
  for (std::size_t k = 0; k < static_cast<std::size_t>(bad * static_cast<double>(n) + 0.5); ++k) r.disturbed[order[k]] = true;
  r.error_m.assign(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    Vec3 axis(u(rng), u(rng), u(rng));
    const double angle = spread_deg * std::abs(u(rng)) * M_PI / 180.0;
    const Mat3 R = base * rotation_from_rotvec(axis.normalized() * angle);
    Vec3 t = r.pivot - R * r.tip + Vec3(noise(rng), noise(rng), noise(rng));
    if (r.disturbed[i]) {
      const Vec3 e(0.040 * u(rng), 0.040 * u(rng), 0.040 * u(rng));
      t += e;
      r.error_m[i] = e.norm();
    }
    r.poses.push_back(make_transform(R, t));
  }
  return r;
}

TEST(PivotCalibration, TheRobustFitFindsTheTipThroughAQuarterOrMoreOfBadPoses) {
  PivotOptions robust;
  robust.robust = true;
  for (const double bad : {0.0, 0.25, 0.40}) {
    for (const unsigned seed : {1u, 2u, 3u, 4u, 5u}) {
      const Recording rec = record(seed, bad);
      const auto r = calibrate_pivot(rec.poses, robust);
      ASSERT_TRUE(r) << r.error().message;
      SCOPED_TRACE(testing::Message() << "seed " << seed << ", " << 100 * bad << " % bad: " << r->message);
      EXPECT_EQ(r->verdict, PivotVerdict::ok);
      EXPECT_LT((r->tip_in_receiver - rec.tip).norm(), 0.5e-3);
      EXPECT_LT((r->pivot_in_tracker - rec.pivot).norm(), 1e-3);
      // Which were left out: only disturbed poses, and every pose moved by over 3 mm.
      std::size_t disturbed = 0, caught = 0;
      for (std::size_t i : r->outliers) EXPECT_TRUE(rec.disturbed[i]) << "pose " << i << " was good";
      for (std::size_t i = 0; i < rec.poses.size(); ++i) {
        if (rec.error_m[i] <= 3e-3) continue;
        ++disturbed;
        const bool out = std::find(r->outliers.begin(), r->outliers.end(), i) != r->outliers.end();
        caught += out;
        EXPECT_TRUE(out) << "pose " << i << ", moved " << rec.error_m[i] * 1e3 << " mm, was kept";
      }
      EXPECT_EQ(r->inliers + r->outliers.size(), r->total);
      EXPECT_NE(r->message.find(std::to_string(r->inliers) + "/400 poses kept"), std::string::npos);
      if (seed == 1u) {
        std::printf("%2.0f %% bad: %zu of %zu moved over 3 mm left out, %zu in all; tip %.3f mm, pivot %.3f mm off\n",
                    100 * bad, caught, disturbed, r->outliers.size(), (r->tip_in_receiver - rec.tip).norm() * 1e3,
                    (r->pivot_in_tracker - rec.pivot).norm() * 1e3);
      }
    }
  }
}

TEST(PivotCalibration, ARecordingMostlyBadIsRefusedAsSuch) {
  PivotOptions robust;
  robust.robust = true;
  for (const unsigned seed : {1u, 2u, 3u}) {
    const auto r = calibrate_pivot(record(seed, 0.60).poses, robust);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(r->verdict, PivotVerdict::mostly_bad) << r->message;
    EXPECT_NE(r->message.find("the recording is mostly bad"), std::string::npos) << r->message;
    EXPECT_EQ(r->message.find("hold the tip still"), std::string::npos) << r->message;
  }
}

TEST(PivotCalibration, WithoutRobustABadRecordingStillFailsAsBefore) {
  // The plain fit is unchanged: a quarter of bad poses drags it off, and it says so.
  const auto r = calibrate_pivot(record(1, 0.25).poses);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->verdict, PivotVerdict::error_too_high);
  EXPECT_EQ(r->inliers, 400u);
  EXPECT_TRUE(r->outliers.empty());
}

}  // namespace
}  // namespace arkiosk::calib
