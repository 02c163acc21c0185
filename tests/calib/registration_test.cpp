// Landmark registration (Eq. 3), image-landmark registration (PnP) and the tracker
// chain, against synthetic scenes with known poses and the closed-form statistics of
// Fitzpatrick's FRE/TRE model.
#include <algorithm>
#include <numbers>
#include <numeric>
#include <random>

#include <fmt/format.h>

#include <gtest/gtest.h>

#include "arkiosk/calib/image_registration.hpp"
#include "arkiosk/calib/point_registration.hpp"
#include "arkiosk/calib/tracker_chain.hpp"

namespace arkiosk::calib {
namespace {

Transform random_pose(std::mt19937& rng, double max_translation) {
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> t(-max_translation, max_translation);
  const Quat q = Quat(n(rng), n(rng), n(rng), n(rng)).normalized();
  return make_transform(q, Vec3(t(rng), t(rng), t(rng)));
}

double rotation_error_deg(const Transform& a, const Transform& b) {
  return angle_between(Quat(a.linear()), Quat(b.linear())) * 180.0 / std::numbers::pi;
}

// Six landmarks on a 20 cm object, not coplanar.
const std::vector<Vec3> kLandmarks = {{0, 0, 0},       {0.2, 0, 0},       {0, 0.15, 0},
                                      {0, 0, 0.1},     {0.18, 0.14, 0.02}, {0.05, 0.12, 0.09}};

TEST(PointRegistration, RecoversAnExactPose) {
  std::mt19937 rng(1);
  for (int trial = 0; trial < 20; ++trial) {
    const Transform truth = random_pose(rng, 1.0);
    std::vector<Vec3> world;
    for (const Vec3& p : kLandmarks) world.push_back(truth * p);
    const auto r = register_points(kLandmarks, world);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_LT(rotation_error_deg(r->T_world_model, truth), 1e-6);
    EXPECT_LT((r->T_world_model.translation() - truth.translation()).norm(), 1e-9);
    EXPECT_LT(r->fre_m, 1e-9);
    EXPECT_TRUE(is_rotation(r->T_world_model.linear(), 1e-9));
  }
}

// With isotropic Gaussian localisation noise of sigma per axis on the world points,
// N * FRE^2 / sigma^2 is chi-squared with 3N - 6 degrees of freedom (to first order), and
// TRE^2 at a target follows Fitzpatrick's formula with FLE^2 = 3 sigma^2.
TEST(PointRegistration, FreAndTreFollowFitzpatricksStatistics) {
  std::mt19937 rng(2);
  const double sigma = 0.0005;
  std::normal_distribution<double> noise(0.0, sigma);
  const std::vector<Vec3> targets = {{0.1, 0.07, 0.04}, {0.5, 0.3, -0.2}};
  const int trials = 4000;
  const double n = static_cast<double>(kLandmarks.size());
  double fre2 = 0, fle2_estimated = 0;
  std::vector<double> tre2(targets.size(), 0.0), predicted(targets.size(), 0.0);
  for (int trial = 0; trial < trials; ++trial) {
    const Transform truth = random_pose(rng, 0.5);
    std::vector<Vec3> world;
    for (const Vec3& p : kLandmarks) world.push_back(truth * p + Vec3(noise(rng), noise(rng), noise(rng)));
    const auto r = register_points(kLandmarks, world, targets);
    ASSERT_TRUE(r) << r.error().message;
    fre2 += r->fre_m * r->fre_m;
    fle2_estimated += r->fle_m * r->fle_m;
    for (std::size_t k = 0; k < targets.size(); ++k) {
      tre2[k] += (r->targets[k].target_world - truth * targets[k]).squaredNorm();
      predicted[k] = expected_tre(kLandmarks, targets[k], std::sqrt(3.0) * sigma);
    }
  }
  const double dof = 3 * n - 6;
  const double expected_fre2 = dof / n * sigma * sigma;
  const double standard_error = sigma * sigma / n * std::sqrt(2 * dof / trials);
  std::printf("mean FRE^2 %.4g m^2, expected %.4g +- %.2g\n", fre2 / trials, expected_fre2, standard_error);
  EXPECT_NEAR(fre2 / trials, expected_fre2, 4 * standard_error);
  // The FLE the FRE implies is unbiased (in the mean square) for the true 3 sigma^2.
  EXPECT_NEAR(fle2_estimated / trials, 3 * sigma * sigma, 0.05 * 3 * sigma * sigma);
  for (std::size_t k = 0; k < targets.size(); ++k) {
    const double measured = std::sqrt(tre2[k] / trials);
    std::printf("target %zu: RMS TRE %.4f mm, Fitzpatrick predicts %.4f mm\n", k, 1e3 * measured,
                1e3 * predicted[k]);
    EXPECT_NEAR(measured, predicted[k], 0.06 * predicted[k]);
  }
  EXPECT_GT(predicted[1], 2 * predicted[0]);  // far from the landmarks, the error grows
}

TEST(PointRegistration, RefusesBadSetsAndSaysWhich) {
  std::vector<Vec3> world = kLandmarks;
  auto r = register_points(kLandmarks, std::span(world).first(5));
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("the model has 6 and the world 5"), std::string::npos) << r.error().message;

  const std::vector<Vec3> line = {{0, 0, 0}, {0.1, 0, 0}, {0.2, 0, 0}, {0.3, 0.0001, 0}};
  r = register_points(line, line);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("collinear"), std::string::npos) << r.error().message;

  r = register_points(std::span(kLandmarks).first(2), std::span(world).first(2));
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("too few landmarks: 2"), std::string::npos);

  world[4] = world[1];
  r = register_points(kLandmarks, world);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("world landmarks 2 and 5 are the same"), std::string::npos) << r.error().message;

  world = kLandmarks;
  world[2].y() = std::nan("");
  r = register_points(kLandmarks, world);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("world point 3 is not finite"), std::string::npos) << r.error().message;
}

TEST(PointRegistration, AWrongPairingFailsTheGateAndARobustLossSurvivesOneBadTouch) {
  std::mt19937 rng(4);
  const Transform truth = random_pose(rng, 0.5);
  std::vector<Vec3> model = kLandmarks;
  model.push_back({0.1, 0.05, 0.12});
  model.push_back({0.15, 0.02, 0.06});
  std::vector<Vec3> world;
  for (const Vec3& p : model) world.push_back(truth * p);
  std::swap(world[1], world[2]);
  auto r = register_points(model, world);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->verdict, RegistrationVerdict::error_too_high);
  EXPECT_NE(r->message.find("error too high"), std::string::npos);

  std::swap(world[1], world[2]);
  world[3] += Vec3(0.03, 0, 0);  // one touch 3 cm off
  const auto plain = register_points(model, world);
  PointRegistrationOptions robust;
  robust.robust_loss_m = 0.001;
  const auto huber = register_points(model, world, {}, robust);
  ASSERT_TRUE(plain && huber);
  const double plain_error = (plain->T_world_model.translation() - truth.translation()).norm();
  const double huber_error = (huber->T_world_model.translation() - truth.translation()).norm();
  std::printf("one bad touch: translation error %.2f mm plain, %.2f mm with a Huber loss\n",
              1e3 * plain_error, 1e3 * huber_error);
  EXPECT_LT(huber_error, 0.5 * plain_error);
}

// Eight landmarks on a 20 cm object, and a target inside it.
std::vector<Vec3> eight_landmarks() {
  std::vector<Vec3> model = kLandmarks;
  model.push_back({0.1, 0.05, 0.12});
  model.push_back({0.15, 0.02, 0.06});
  return model;
}

struct Touched {
  std::vector<Vec3> world;
  std::vector<std::size_t> wrong;  // sorted
};

// The landmarks touched with per-axis noise `sigma`; `wrong` of them wrong: either
// moved 5 to 40 mm in a random direction (a touch off its mark), or their points passed
// round (wrong pairings: two swapped, three in a cycle).
Touched touch(const std::vector<Vec3>& model, const Transform& truth, double sigma, int wrong, bool swap,
              std::mt19937& rng) {
  std::normal_distribution<double> noise(0.0, sigma), direction(0.0, 1.0);
  std::uniform_real_distribution<double> distance(0.005, 0.040);
  Touched t;
  for (const Vec3& p : model) t.world.push_back(truth * p + Vec3(noise(rng), noise(rng), noise(rng)));
  std::vector<std::size_t> order(model.size());
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), rng);
  t.wrong.assign(order.begin(), order.begin() + wrong);
  std::sort(t.wrong.begin(), t.wrong.end());
  if (swap) {  // each wrong one given the next one's point
    const Vec3 first = t.world[t.wrong[0]];
    for (std::size_t k = 0; k + 1 < t.wrong.size(); ++k) t.world[t.wrong[k]] = t.world[t.wrong[k + 1]];
    t.world[t.wrong.back()] = first;
  } else {
    for (std::size_t i : t.wrong)
      t.world[i] += distance(rng) * Vec3(direction(rng), direction(rng), direction(rng)).normalized();
  }
  return t;
}

PointRegistrationOptions robust_options() {
  PointRegistrationOptions o;
  o.robust = true;
  return o;
}

// Acceptance (issue 25): one or two wrong landmarks among eight are found, named and left
// out, and the figures are those of the landmarks kept (a plain fit on them is the
// independent answer). A good landmark is left out as rarely as the gate says.
TEST(PointRegistration, RobustModeNamesAndLeavesOutOneOrTwoWrongLandmarksAmongEight) {
  const std::vector<Vec3> model = eight_landmarks();
  const std::vector<Vec3> targets = {{0.1, 0.07, 0.04}};
  const double sigma = 0.00025;
  std::mt19937 rng(11);
  int cases = 0, exact = 0;
  std::size_t good_left_out = 0, good = 0;
  for (int wrong : {1, 2}) {
    for (bool swap : {false, true}) {
      if (swap && wrong == 1) continue;
      for (int trial = 0; trial < 100; ++trial, ++cases) {
        const Transform truth = random_pose(rng, 1.0);
        const Touched t = touch(model, truth, sigma, wrong, swap, rng);
        const auto r = register_points(model, t.world, targets, robust_options());
        ASSERT_TRUE(r) << r.error().message;
        EXPECT_EQ(r->verdict, RegistrationVerdict::ok) << r->message;
        EXPECT_EQ(r->max_left_out, 2u);
        for (std::size_t i : t.wrong) {
          EXPECT_NE(std::find(r->outliers.begin(), r->outliers.end(), i), r->outliers.end())
              << "trial " << trial << ": wrong landmark " << i + 1 << " kept: " << r->message;
          EXPECT_NE(r->message.find(fmt::format("{} (off by", i + 1)), std::string::npos) << r->message;
          EXPECT_GT(r->residual_m[i], 0.003);  // reported against the good landmarks' fit
        }
        good_left_out += r->outliers.size() - std::min(r->outliers.size(), t.wrong.size());
        good += model.size() - t.wrong.size();
        exact += r->outliers == t.wrong;
        EXPECT_NE(r->message.find(fmt::format("over {} of 8 landmarks", 8 - r->outliers.size())), std::string::npos)
            << r->message;

        std::vector<Vec3> kept_model, kept_world;
        for (std::size_t i = 0; i < model.size(); ++i) {
          if (std::find(r->outliers.begin(), r->outliers.end(), i) != r->outliers.end()) continue;
          kept_model.push_back(model[i]);
          kept_world.push_back(t.world[i]);
        }
        const auto plain = register_points(kept_model, kept_world, targets);
        ASSERT_TRUE(plain);
        EXPECT_LT((r->T_world_model.matrix() - plain->T_world_model.matrix()).norm(), 1e-9);
        EXPECT_NEAR(r->fre_m, plain->fre_m, 1e-12);
        EXPECT_NEAR(r->fle_m, plain->fle_m, 1e-12);
        EXPECT_NEAR(r->targets[0].tre_m, plain->targets[0].tre_m, 1e-12);
        EXPECT_LT((r->targets[0].target_world - truth * targets[0]).norm(), 6 * plain->targets[0].tre_m);
      }
    }
  }
  std::printf("%d sets of eight with one or two wrong landmarks: every wrong one named; exactly the wrong "
              "ones in %d; %zu of %zu good landmarks left out too\n",
              cases, exact, good_left_out, good);
  EXPECT_LE(good_left_out, good / 200);  // 0.5 %, five times the gate's design rate
}

// With six landmarks one wrong one can be left out; the five kept still judge it.
TEST(PointRegistration, RobustModeNamesOneWrongLandmarkAmongSix) {
  std::mt19937 rng(14);
  for (int trial = 0; trial < 100; ++trial) {
    const Touched t = touch(kLandmarks, random_pose(rng, 1.0), 0.00025, 1, false, rng);
    const auto r = register_points(kLandmarks, t.world, {}, robust_options());
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(r->max_left_out, 1u);
    EXPECT_EQ(r->verdict, RegistrationVerdict::ok) << r->message;
    EXPECT_EQ(r->outliers, t.wrong) << "trial " << trial << ": " << r->message;
  }
}

// Good sets lose (almost) nothing: the gate leaves out 1 good landmark in 1000 by design.
TEST(PointRegistration, RobustModeKeepsTheLandmarksOfAGoodSet) {
  const std::vector<Vec3> model = eight_landmarks();
  std::mt19937 rng(12);
  std::size_t left_out = 0, landmarks = 0;
  for (double sigma : {0.0, 0.0001, 0.00025, 0.001}) {
    for (int trial = 0; trial < 500; ++trial) {
      const Touched t = touch(model, random_pose(rng, 1.0), sigma, 0, false, rng);
      const auto r = register_points(model, t.world, {}, robust_options());
      ASSERT_TRUE(r) << r.error().message;
      EXPECT_EQ(r->verdict, RegistrationVerdict::ok) << r->message;
      if (sigma == 0.0) {
        EXPECT_TRUE(r->outliers.empty()) << r->message;
      }
      left_out += r->outliers.size();
      landmarks += model.size();
    }
  }
  std::printf("good sets: %zu of %zu good landmarks left out\n", left_out, landmarks);
  EXPECT_LE(left_out, landmarks / 200);  // 0.5 %, five times the gate's design rate
}

TEST(PointRegistration, RobustModeSaysWhenTheLandmarksDisagreeOrAreTooFewToJudge) {
  const std::vector<Vec3> model = eight_landmarks();
  // Three wrong of eight is past what can be left out: no guarantee holds there (a
  // third wrong touch of a few mm can pass among the kept), but nearly every such set
  // is refused, and one refused as disagreeing says so.
  std::mt19937 rng(13);
  int disagree = 0, not_ok = 0;
  for (int trial = 0; trial < 100; ++trial) {
    const Touched t = touch(model, random_pose(rng, 1.0), 0.00025, 3, trial % 2 == 0, rng);
    const auto r = register_points(model, t.world, {}, robust_options());
    ASSERT_TRUE(r) << r.error().message;
    not_ok += r->verdict != RegistrationVerdict::ok;
    if (r->verdict != RegistrationVerdict::landmarks_disagree) continue;
    ++disagree;
    EXPECT_NE(r->message.find("the landmarks disagree: no 6 of the 8 agree on one pose, so more than the 2 that "
                              "can be left out are wrong"),
              std::string::npos)
        << r->message;
  }
  std::printf("three wrong of eight: %d of 100 refused, %d of them as disagreeing\n", not_ok, disagree);
  EXPECT_GE(not_ok, 95);
  EXPECT_GE(disagree, 90);
  // Five landmarks, one wrong: nothing can be told apart, and the message says so.
  const Transform truth = random_pose(rng, 1.0);
  std::vector<Vec3> five(model.begin(), model.begin() + 5), world;
  for (const Vec3& p : five) world.push_back(truth * p);
  world[2] += Vec3(0.02, 0, 0);
  const auto r = register_points(five, world, {}, robust_options());
  ASSERT_TRUE(r);
  EXPECT_TRUE(r->outliers.empty());
  EXPECT_EQ(r->max_left_out, 0u);
  EXPECT_EQ(r->verdict, RegistrationVerdict::error_too_high) << r->message;
  EXPECT_NE(r->message.find("with 5 landmarks a wrong one cannot be told apart"), std::string::npos) << r->message;

  PointRegistrationOptions bad = robust_options();
  bad.outlier_p = 0.7;
  const auto refused = register_points(model, model, {}, bad);
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().message.find("outlier_p 0.7"), std::string::npos) << refused.error().message;
}

CameraModel test_camera(Distortion d = {}) {
  Intrinsics k;
  k.fx = 800;
  k.fy = 805;
  k.cx = 320;
  k.cy = 240;
  k.distortion = d;
  return *CameraModel::create(k, {640, 480});
}

std::vector<PointPixel> observe(const CameraModel& camera, const Transform& T_camera_model,
                                const std::vector<Vec3>& points, double noise_px, std::mt19937& rng) {
  std::normal_distribution<double> noise(0.0, noise_px);
  std::vector<PointPixel> out;
  for (const Vec3& p : points) {
    const auto px = camera.project(T_camera_model * p);
    EXPECT_TRUE(px.has_value());
    out.push_back({p, *px + Vec2(noise(rng), noise(rng))});
  }
  return out;
}

Transform object_in_front(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-0.4, 0.4);
  return make_transform(rotation_from_rotvec(Vec3(u(rng), u(rng), u(rng))), Vec3(0.1 * u(rng), 0.1 * u(rng), 0.8));
}

TEST(ImageRegistration, RecoversA3dModelsPoseWithDistortion) {
  const CameraModel camera = test_camera({-0.2, 0.05, 0.001, -0.0005, 0});
  std::mt19937 rng(5);
  for (int trial = 0; trial < 20; ++trial) {
    const Transform truth = object_in_front(rng);
    const auto obs = observe(camera, truth, kLandmarks, 0.2, rng);
    const auto r = register_image(obs, camera);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_FALSE(r->planar);
    ASSERT_EQ(r->candidates.size(), 1u);
    EXPECT_EQ(r->verdict, RegistrationVerdict::ok) << r->message;
    EXPECT_LT(r->candidates[0].rms_px, 0.5);
    EXPECT_LT(rotation_error_deg(r->candidates[0].T_camera_model, truth), 1.0);
    EXPECT_LT((r->candidates[0].T_camera_model.translation() - truth.translation()).norm(), 0.01);
  }
}

TEST(ImageRegistration, APlanarSetGivesBothPosesWithTheirErrors) {
  const CameraModel camera = test_camera();
  const std::vector<Vec3> square = {{0, 0, 0}, {0.1, 0, 0}, {0.1, 0.1, 0}, {0, 0.1, 0}};
  std::mt19937 rng(6);
  const Transform truth = make_transform(rotation_from_rotvec(Vec3(0.5, 0.2, 0)), Vec3(0, 0, 0.6));
  const auto r = register_image(observe(camera, truth, square, 0.0, rng), camera);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_TRUE(r->planar);
  ASSERT_EQ(r->candidates.size(), 2u);
  EXPECT_LE(r->candidates[0].rms_px, r->candidates[1].rms_px);
  EXPECT_LT(r->candidates[0].rms_px, 1e-6);
  EXPECT_LT(rotation_error_deg(r->candidates[0].T_camera_model, truth), 1e-4);
  EXPECT_GT(rotation_error_deg(r->candidates[1].T_camera_model, truth), 1.0);  // the flip
  std::printf("planar: best %.2g px, flipped %.3f px\n", r->candidates[0].rms_px, r->candidates[1].rms_px);
}

TEST(ImageRegistration, RefusesTooFewAndCollinearLandmarks) {
  const CameraModel camera = test_camera();
  std::mt19937 rng(7);
  const Transform pose = object_in_front(rng);
  auto obs = observe(camera, pose, kLandmarks, 0.0, rng);
  auto r = register_image(std::span(obs).first(3), camera);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("too few landmarks: 3"), std::string::npos);
  const std::vector<Vec3> line = {{0, 0, 0}, {0.05, 0, 0}, {0.1, 0, 0}, {0.15, 0, 0}};
  r = register_image(observe(camera, pose, line, 0.0, rng), camera);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("collinear"), std::string::npos);
}

// The whole chain with known frames: pointer tip -> tracker_to_world -> camera mount ->
// the camera's world pose at any later tracker sample.
TEST(TrackerChain, ATrackedCamerasWorldPoseFollowsFromTheCalibratedChain) {
  std::mt19937 rng(8);
  const Transform T_world_tracker = random_pose(rng, 1.0);
  const Vec3 tip(0.01, -0.02, 0.15);
  const std::vector<Vec3> world_landmarks = {{0, 0, 0}, {1, 0, 0}, {0, 0.8, 0}, {0.2, 0.3, 0.5}};
  std::vector<Transform> touches;
  for (const Vec3& w : world_landmarks) {
    // Any pointer orientation, positioned so that its tip is on the landmark.
    const Transform T = random_pose(rng, 0.1);
    const Vec3 tip_tracker = T_world_tracker.inverse() * w;
    touches.push_back(make_transform(Mat3(T.linear()), tip_tracker - T.linear() * tip));
  }
  const auto reg = register_tracker_to_world(touches, tip, world_landmarks);
  ASSERT_TRUE(reg) << reg.error().message;
  EXPECT_LT((reg->T_world_model.matrix() - T_world_tracker.matrix()).norm(), 1e-9);

  const Transform T_receiver_camera = random_pose(rng, 0.1);
  std::vector<Transform> camera_views, receiver_views;
  for (int v = 0; v < 3; ++v) {
    const Transform T_tracker_receiver = random_pose(rng, 1.0);
    receiver_views.push_back(T_tracker_receiver);
    camera_views.push_back((T_world_tracker * T_tracker_receiver * T_receiver_camera).inverse());
  }
  const auto mount = calibrate_camera_mount(camera_views, receiver_views, reg->T_world_model);
  ASSERT_TRUE(mount) << mount.error().message;
  EXPECT_LT((mount->T_receiver_camera.matrix() - T_receiver_camera.matrix()).norm(), 1e-9);
  EXPECT_LT(mount->rotation_spread_deg, 1e-6);

  const Transform later = random_pose(rng, 1.0);
  const Transform truth = T_world_tracker * later * T_receiver_camera;
  EXPECT_LT((camera_in_world(reg->T_world_model, later, mount->T_receiver_camera).matrix() - truth.matrix()).norm(), 1e-9);
}

}  // namespace
}  // namespace arkiosk::calib
