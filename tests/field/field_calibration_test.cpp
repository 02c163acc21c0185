// The app's side of the field flows without devices: a real Menu fed button events, a
// real FieldCalibration fed pointer samples, and the state store on disk. The HIL test
// (tests/hil/field_calibration_hil_test.cpp) runs the same flows through the emulated
// buttons, tracker and camera; this one covers what is awkward there: bad setups,
// process death during a save, and what a rejected result leaves behind.
#include <gtest/gtest.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <sstream>
#include <thread>
#include <sys/wait.h>
#include <unistd.h>

#include "arkiosk/field/field.hpp"
#include "arkiosk/calib/stored.hpp"

namespace arkiosk {
namespace {

using field::Screen;
using field::TopItem;
using field::place_of;
using gpio::Button;
namespace fs = std::filesystem;

constexpr double kDeg = std::numbers::pi / 180.0;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("arkiosk-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

// A menu and the flows on one thread, with button presses a second apart (past every guard).
struct Bench {
  field::Menu menu;
  field::FieldCalibration field;
  TimeNs t = 1'000'000'000;

  void press(Button b) {
    t += 1'000'000'000;
    menu.on_button({b, gpio::Action::press, t});
    menu.on_tick(t);
    run();
  }
  void run() {
    for (auto c = menu.take_commands(); !c.empty(); c = menu.take_commands()) field.carry_out(c, menu);
  }
  // Pivots about `tip` (in the receiver) until the flow has its poses.
  void pivot(const Vec3& tip, int poses) {
    for (int i = 0; i < 4 * poses && menu.screen() == Screen::pointer_collecting; ++i) {
      t += 10'000'000;
      const Transform R(Eigen::AngleAxisd(i * 7.0 * kDeg, Vec3::UnitZ()) *
                        Eigen::AngleAxisd((20.0 + 10.0 * std::sin(i)) * kDeg, Vec3::UnitX()));
      const Transform T = Eigen::Translation3d(Vec3(0.2, 0.1, 0.9)) * R * Eigen::Translation3d(-tip);
      field.on_pointer(control::pointer_sample(t, true, false, T), menu);
      run();
    }
  }
  // One whole pointer flow from the top menu; ends on its verdict screen.
  void pointer_flow(const Vec3& tip, int poses) {
    while (menu.view().selected != place_of(TopItem::pointer)) press(Button::down);
    press(Button::ok);
    t += 2'000'000'000;   // past the countdown
    menu.on_tick(t);
    run();
    pivot(tip, poses);
  }
  // Calibrates the pointer (10 poses about `tip`), accepts it, and starts the registration.
  void start_registration(const Vec3& tip) {
    pointer_flow(tip, 10);
    EXPECT_EQ(menu.screen(), Screen::verdict);
    press(Button::ok);  // accept: registration needs the tip
    while (menu.view().selected != place_of(TopItem::registration)) press(Button::down);
    press(Button::ok);
  }
};

// The flows of `setup` with an open menu.
Bench bench(const field::FieldCalibrationSetup& setup) {
  auto field = field::FieldCalibration::create(setup);
  EXPECT_TRUE(field) << field.error().message;
  field::MenuOptions options;
  options.countdown_s = 1.0;
  auto menu = field::Menu::create(options);
  EXPECT_TRUE(menu);
  Bench b{std::move(*menu), std::move(*field)};
  b.press(Button::ok);  // open the menu
  return b;
}

Bench bench(const fs::path& dir, int poses = 10) {
  field::FieldCalibrationSetup setup;
  setup.state_dir = dir;
  setup.pivot_poses = poses;
  return bench(setup);
}

TEST(FieldCalibration, BadSetupsAreRefusedNamingTheSetting) {
  const fs::path dir = fresh_dir("field-setup");
  const auto message = [&](auto change) {
    field::FieldCalibrationSetup s;
    s.state_dir = dir;
    change(s);
    auto f = field::FieldCalibration::create(s);
    return f ? std::string("accepted") : f.error().message;
  };
  EXPECT_NE(message([](auto& s) { s.pivot_poses = 3; }).find("pivot_poses"), std::string::npos);
  EXPECT_NE(message([](auto& s) { s.distinct_deg = 0; }).find("distinct_deg"), std::string::npos);
  EXPECT_NE(message([](auto& s) { s.distinct_deg = NAN; }).find("distinct_deg"), std::string::npos);
  EXPECT_NE(message([](auto& s) { s.touch_window_s = -1; }).find("touch window"), std::string::npos);
  EXPECT_NE(message([](auto& s) { s.target.columns = 1; }).find("target"), std::string::npos);
  EXPECT_NE(message([](auto& s) { s.state_dir = "/proc/no-such-dir/state"; }), "accepted");
  fs::remove_all(dir);
}

TEST(FieldCalibration, APivotAcceptedIsStoredAndARejectedOneChangesNothing) {
  const fs::path dir = fresh_dir("field-pivot");
  Bench b = bench(dir);
  const Vec3 tip_a(0.01, 0.0, 0.15), tip_b(-0.02, 0.01, 0.12);
  b.pointer_flow(tip_a, 10);
  ASSERT_EQ(b.menu.screen(), Screen::verdict);
  b.press(Button::ok);  // accept
  auto store = StateStore::open(dir);
  ASSERT_TRUE(store);
  auto tip = calib::load_pointer_tip(*store);
  ASSERT_TRUE(tip) << tip.error().message;
  EXPECT_LT((*tip - tip_a).norm(), 1e-6);
  const std::string saved = slurp(dir / "pointer.json");

  b.pointer_flow(tip_b, 10);
  ASSERT_EQ(b.menu.screen(), Screen::verdict);
  b.press(Button::back);  // reject
  EXPECT_EQ(slurp(dir / "pointer.json"), saved) << "a rejected calibration changes nothing on disk";
  EXPECT_EQ(b.menu.screen(), Screen::top);
  fs::remove_all(dir);
}

TEST(FieldCalibration, HoldingThePointerStillAddsNoPoses) {
  const fs::path dir = fresh_dir("field-still");
  Bench b = bench(dir);
  while (b.menu.view().selected != place_of(TopItem::pointer)) b.press(Button::down);
  b.press(Button::ok);
  b.t += 2'000'000'000;
  b.menu.on_tick(b.t);
  b.run();
  ASSERT_EQ(b.menu.screen(), Screen::pointer_collecting);
  const Transform still = Eigen::Translation3d(Vec3(0.2, 0.1, 0.9)) * Transform(Eigen::AngleAxisd(0.3, Vec3::UnitX()));
  for (int i = 0; i < 1000; ++i) {
    b.t += 1'000'000;
    // Tremor of 1 degree: less than distinct_deg (3) from the one pose kept.
    const Transform shaken = still * Transform(Eigen::AngleAxisd(1.0 * kDeg * std::sin(i), Vec3::UnitY()));
    b.field.on_pointer(control::pointer_sample(b.t, true, false, shaken), b.menu);
    b.run();
  }
  EXPECT_EQ(b.menu.screen(), Screen::pointer_collecting);
  ASSERT_TRUE(b.menu.view().progress);
  EXPECT_NEAR(*b.menu.view().progress, 1.0 / 10.0, 1e-9) << "1000 samples of one held pose are one pose";
  fs::remove_all(dir);
}

TEST(FieldCalibration, RegistrationWithoutAPointerCalibrationSaysSoAndStartsNothing) {
  const fs::path dir = fresh_dir("field-noreg");
  field::FieldCalibrationSetup setup;
  setup.state_dir = dir;
  setup.landmarks = {{"a", Vec3(0, 0, 0)}, {"b", Vec3(1, 0, 0)}, {"c", Vec3(0, 1, 0)}};
  auto field = field::FieldCalibration::create(setup);
  ASSERT_TRUE(field);
  auto menu = field::Menu::create();
  ASSERT_TRUE(menu);
  Bench b{std::move(*menu), std::move(*field)};
  b.press(Button::ok);
  while (b.menu.view().selected != place_of(TopItem::registration)) b.press(Button::down);
  b.press(Button::ok);
  EXPECT_EQ(b.menu.screen(), Screen::flow_error);
  EXPECT_FALSE(b.menu.running());
  fs::remove_all(dir);
}

// A touch takes the pose held as OK is pressed. Samples measured 1.5 s before the press
// (a reader that far behind) may be from before the tip reached the landmark: the touch
// is refused, and the landmark stays, rather than recorded in the wrong place. The
// menu's clock here is the bench's; the samples' is the real clock.
TEST(FieldCalibration, ATouchTakesTheHeldPoseButRefusesOneMeasuredLongBefore) {
  const fs::path dir = fresh_dir("field-touch");
  field::FieldCalibrationSetup setup;
  setup.state_dir = dir;
  setup.pivot_poses = 10;
  setup.landmarks = {{"a", Vec3(0, 0, 0)}, {"b", Vec3(1, 0, 0)}, {"c", Vec3(0, 1, 0)}};
  Bench b = bench(setup);
  const Vec3 tip(0.0, 0.0, 0.15);
  b.start_registration(tip);
  ASSERT_EQ(b.menu.screen(), Screen::registration_touch);
  ASSERT_EQ(b.menu.view().landmark, 0);

  // The tip held on a landmark, in 50 samples 1 ms apart, the newest measured `age` ago.
  const auto hold = [&](const Vec3& p, TimeNs age) {
    for (int i = 0; i < 50; ++i) {
      const TimeNs measured = monotonic_ns() - age - (49 - i) * 1'000'000;
      b.field.on_pointer(control::pointer_sample(measured, true, false, Transform(Eigen::Translation3d(p - tip))), b.menu);
    }
  };
  hold(Vec3(0, 0, 0), 0);
  b.press(Button::ok);
  EXPECT_EQ(b.menu.view().landmark, 1) << "the pose held at the press is recorded";

  hold(Vec3(1, 0, 0), 1'500'000'000);
  b.press(Button::ok);
  EXPECT_EQ(b.menu.view().landmark, 1) << "a pose measured 1.5 s before the press is not a touch";
  hold(Vec3(1, 0, 0), 0);
  b.press(Button::ok);
  EXPECT_EQ(b.menu.view().landmark, 2) << "held again, it is";
  fs::remove_all(dir);
}

// Acceptance (issue 25): the field's registration is robust. Eight landmarks, one
// touched 20 mm off its mark: the verdict screen names it as left out before the
// technician accepts, and the pose saved is the one the seven others give (the truth:
// the identity, as the tip is held exactly on the other seven).
TEST(FieldCalibration, ARobustRegistrationNamesTheWrongTouchAndSavesThePoseWithoutIt) {
  const fs::path dir = fresh_dir("field-robust-reg");
  field::FieldCalibrationSetup setup;
  setup.state_dir = dir;
  setup.pivot_poses = 10;
  setup.registration.robust = true;
  setup.touch_window_s = 0.002;
  const std::vector<Vec3> marks = {{0, 0, 0},         {0.2, 0, 0},        {0, 0.15, 0},    {0, 0, 0.1},
                                   {0.18, 0.14, 0.02}, {0.05, 0.12, 0.09}, {0.1, 0.05, 0.12}, {0.15, 0.02, 0.06}};
  const std::vector<std::string> names = {"a", "b", "knob", "d", "e", "f", "g", "h"};
  for (std::size_t i = 0; i < marks.size(); ++i) setup.landmarks.push_back({names[i], marks[i]});
  Bench b = bench(setup);
  const Vec3 tip(0.0, 0.0, 0.15);
  b.start_registration(tip);
  ASSERT_EQ(b.menu.screen(), Screen::registration_touch);
  for (std::size_t i = 0; i < marks.size(); ++i) {
    // Each touch's samples on their own, 5 ms after the last touch's, in a 2 ms window.
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    const Vec3 touched = marks[i] + (i == 2 ? Vec3(0.02, 0, 0) : Vec3::Zero());
    for (int k = 0; k < 5; ++k) {
      b.field.on_pointer(
          control::pointer_sample(monotonic_ns(), true, false, Transform(Eigen::Translation3d(touched - tip))), b.menu);
    }
    b.press(Button::ok);
  }
  ASSERT_EQ(b.menu.screen(), Screen::verdict);
  const field::MenuView v = b.menu.view();
  ASSERT_GE(v.body.size(), 3u);
  EXPECT_EQ(v.body[1], "Left out: 1 of 8 landmarks (knob)");
  EXPECT_NE(v.body[2].find("left out landmark 3 (off by 20.0 mm)"), std::string::npos) << v.body[2];
  EXPECT_EQ(v.legend, "OK: accept  Back: reject");
  b.press(Button::ok);
  auto store = StateStore::open(dir);
  ASSERT_TRUE(store);
  auto saved = store->load(calib::kObjectState, "object_registration");
  ASSERT_TRUE(saved) << saved.error().message;
  const auto& t = saved->data["transform"]["translation_m"];
  EXPECT_LT(Vec3(t[0].get<double>(), t[1].get<double>(), t[2].get<double>()).norm(), 1e-6) << saved->data.dump();
  fs::remove_all(dir);
}

// Power loss (here SIGKILL, at random instants) while a flow saves its result leaves the
// previous document whole, or the new one: never a torn file, never a lost calibration,
// and never a change to another calibration's document.
TEST(FieldCalibration, KillingTheProcessDuringSavesLeavesThePreviousCalibrationIntact) {
  const fs::path dir = fresh_dir("field-kill");
  const Vec3 tip_a(0.01, 0.0, 0.15), tip_b(-0.02, 0.01, 0.12);
  {
    auto store = StateStore::open(dir);
    ASSERT_TRUE(store);
    calib::PivotResult first;
    first.tip_in_receiver = tip_a;
    ASSERT_TRUE(store->save(calib::kPointerState, calib::pointer_document(first)));
    StateDocument camera;
    camera.kind = "camera_calibration";
    camera.data = {{"untouched", true}};
    ASSERT_TRUE(store->save(calib::kCameraState, camera));
  }
  const std::string camera_before = slurp(dir / "camera.json");
  std::mt19937 random(20261213);
  int torn = 0, new_seen = 0, old_seen = 0, inside_save = 0;
  // At least 40 kills, and on until 5 of them came inside a save (fast storage makes a
  // save's window short), at most 400.
  int trials = 0;
  for (int trial = 0; trial < 400 && (trial < 40 || inside_save < 5); ++trial, ++trials) {
    int ready[2];
    ASSERT_EQ(::pipe(ready), 0);
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {  // accept pointer calibrations, alternating tips, until killed
      ::close(ready[0]);
      Bench b = bench(dir);
      for (int i = 0;; ++i) {
        b.pointer_flow(i % 2 ? tip_a : tip_b, 10);
        if (b.menu.screen() != Screen::verdict) ::_exit(3);
        if (i == 0) {
          const char byte = 1;
          if (::write(ready[1], &byte, 1) != 1) ::_exit(4);
        }
        b.press(Button::ok);  // accept: the save
      }
    }
    ::close(ready[1]);
    char byte = 0;
    ASSERT_EQ(::read(ready[0], &byte, 1), 1) << "the child never reached its first verdict";
    ::close(ready[0]);
    std::this_thread::sleep_for(std::chrono::microseconds(std::uniform_int_distribution<int>(0, 40000)(random)));
    ::kill(child, SIGKILL);
    int status = 0;
    ASSERT_EQ(::waitpid(child, &status, 0), child);
    ASSERT_TRUE(WIFSIGNALED(status)) << "the child ended by itself: status " << status;

    // Read before any open() tidies the folder: the document itself must be whole. A
    // temporary file left behind says the kill came inside a save.
    for (const auto& entry : fs::directory_iterator(dir))
      if (entry.path().filename().string().find(".tmp-") != std::string::npos) {
        ++inside_save;
        break;
      }
    auto doc = parse_state_document(slurp(dir / "pointer.json"), "pointer.json", "pointer_calibration");
    if (!doc) {
      ++torn;
      ADD_FAILURE() << "trial " << trial << ": " << doc.error().message;
      continue;
    }
    auto store = StateStore::open(dir);
    ASSERT_TRUE(store);
    auto tip = calib::load_pointer_tip(*store);
    ASSERT_TRUE(tip) << tip.error().message;
    const bool is_a = (*tip - tip_a).norm() < 1e-6, is_b = (*tip - tip_b).norm() < 1e-6;
    EXPECT_TRUE(is_a || is_b) << "trial " << trial << ": a tip that was never accepted";
    old_seen += is_a;
    new_seen += is_b;
    EXPECT_EQ(slurp(dir / "camera.json"), camera_before) << "a save of the pointer touched the camera's document";
  }
  std::printf("%d kills, %d inside a save: %d torn, %d left the first tip, %d the second\n", trials, inside_save,
              torn, old_seen, new_seen);
  EXPECT_GT(inside_save, 0) << "no kill came during a save: the test proved nothing";
  EXPECT_EQ(torn, 0);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace arkiosk
