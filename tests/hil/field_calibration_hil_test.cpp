// The three field-calibration flows end to end on emulated hardware (issue 8): the
// buttons are the real libgpiod under the emulated GPIO chip (presses with 5 ms of
// contact bounce), the pointer is the real hidapi and TrackerStream under the emulated
// tracker, and the camera renders a chessboard of known geometry through a pinhole of
// known intrinsics. Both emulators share this process's umockdev testbed; run under
// umockdev-wrapper.
//
// The truth is what the emulation was told: the pointer's tip offset and pivot point,
// the table's pose in the table scene (its landmarks touched with the calibrated tip),
// and the target camera's intrinsics. The stored results must match it: tip within
// 1 mm, registration within 2 mm / 0.5 deg, intrinsics within 1 %.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <mutex>
#include <numbers>
#include <sstream>
#include <thread>

#include "arkiosk/field/field.hpp"
#include "arkiosk/runtime/runtime.hpp"
#include "arkiosk/control/control.hpp"
#include "arkiosk/calib/stored.hpp"
#include "arkiosk/gpio/buttons.hpp"
#include "arkiosk/hil/motions.hpp"
#include "arkiosk/hil/tracker_emulator.hpp"
#include "arkiosk/hil_camera/target_camera.hpp"
#include "arkiosk/hil_gpio/gpio_chip_emulator.hpp"
#include "arkiosk/render/scene.hpp"
#include "arkiosk/tracker/stream.hpp"

namespace arkiosk {
namespace {

using namespace std::chrono_literals;
using field::Flow;
using field::Screen;
using field::TopItem;
using field::place_of;
using gpio::Button;
namespace fs = std::filesystem;

constexpr double kDeg = std::numbers::pi / 180.0;
Transform rotation(double deg, const Vec3& axis) { return Transform(Eigen::AngleAxisd(deg * kDeg, axis.normalized())); }
Transform translation(const Vec3& t) { return Transform(Eigen::Translation3d(t)); }

// The emulation's truth.
const Vec3 kTipInReceiver(0.012, -0.008, 0.158);
const Vec3 kPivotInTracker(0.25, 0.10, 0.95);

Intrinsics target_camera_intrinsics() {
  Intrinsics k;
  k.fx = 600;
  k.fy = 598;
  k.cx = 326;
  k.cy = 238;
  return k;
}
constexpr ImageSize kTargetCameraSize{640, 480};

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}
// A stored document's payload (its envelope's save time changes with every save).
nlohmann::json payload(const fs::path& p) {
  auto doc = parse_state_document(slurp(p), p.string(), "pointer_calibration");
  return doc ? doc->data : nlohmann::json("unreadable: " + doc.error().message);
}

// The pointer receiver at time t, as the test scripts it (any thread: the emulator asks).
class PointerScript {
 public:
  void set(std::function<Transform(double)> pose) {
    const std::lock_guard lock(mutex_);
    pose_ = std::move(pose);
  }
  Transform at(double t) const {
    const std::lock_guard lock(mutex_);
    return pose_ ? pose_(t) : translation(Vec3(0.4, 0.0, 0.8));
  }

 private:
  mutable std::mutex mutex_;
  std::function<Transform(double)> pose_;
};

class FieldRig : public ::testing::Test {
 protected:
  void SetUp() override {
    state_dir_ = fs::temp_directory_path() / ("arkiosk-field-" + std::to_string(::getpid()));
    fs::remove_all(state_dir_);

    auto chip = hil::GpioChipEmulator::start();
    ASSERT_TRUE(chip) << chip.error().message;
    chip_ = std::move(*chip);
    hil::EmulatorOptions tracker_options;  // the kernel's 64-report hidraw queue
    auto script = script_;
    auto tracker = hil::TrackerEmulator::start(hil::motion_from([script](double t) {
                                                 hil::ReceiverPoses p;
                                                 p.camera = p.object = Transform::Identity();
                                                 p.pointer = script->at(t);
                                                 return p;
                                               }),
                                               tracker_options);
    ASSERT_TRUE(tracker) << tracker.error().message;
    tracker_ = std::move(*tracker);

    hil::TargetCameraOptions camera_options;
    camera_options.intrinsics = target_camera_intrinsics();
    camera_options.size = kTargetCameraSize;
    camera_options.rate_hz = 0;
    auto camera = hil::TargetCamera::create(camera_options);
    ASSERT_TRUE(camera) << camera.error().message;
    camera_ = std::move(*camera);

    auto scene = render::load_named_scene("table", ARKIOSK_TEST_SCENES);
    ASSERT_TRUE(scene) << scene.error().message;
    scene_ = std::move(*scene);
    ASSERT_TRUE(scene_.rig);
    for (const auto& o : scene_.real)
      if (o.name == "table") T_world_table_ = o.T_world_object;

    field::FieldCalibrationSetup setup;
    setup.state_dir = state_dir_;
    setup.object = "table";
    setup.T_world_tracker = scene_.rig->T_world_tracker;
    for (const auto& l : scene_.landmarks) setup.landmarks.push_back({l.name, T_world_table_.inverse() * l.p_world});
    ASSERT_EQ(setup.landmarks.size(), 4u);
    auto field = field::FieldCalibration::create(setup);
    ASSERT_TRUE(field) << field.error().message;
    field_.emplace(std::move(*field));
    field::MenuOptions menu_options;
    menu_options.countdown_s = 1.0;
    auto menu = field::Menu::create(menu_options);
    ASSERT_TRUE(menu);
    menu_.emplace(std::move(*menu));

    gpio::ButtonsConfig buttons;
    const char* names[] = {"BTN_UP", "BTN_DOWN", "BTN_OK", "BTN_BACK"};
    for (std::size_t i = 0; i < gpio::kButtonCount; ++i) buttons.lines[i] = {"gpiochip0", names[i], true};
    auto opened = gpio::GpioButtons::open(buttons, [this](const gpio::ButtonEvent& e) { button_inbox_.push(e); });
    ASSERT_TRUE(opened) << opened.error().message;
    buttons_ = std::move(*opened);
    tracker::StreamOptions stream_options;
    stream_ = std::make_unique<tracker::TrackerStream>(
        stream_options, [this](const tracker::PoseReport& r, TimeNs t, TimeNs) {
          sample_inbox_.push(control::pointer_sample_of(r, t));
        });
  }

  void TearDown() override {
    if (stream_) stream_->stop();
    if (buttons_) buttons_->stop();
    buttons_.reset();
    stream_.reset();
    tracker_.reset();
    chip_.reset();  // after the driver (hil_gpio)
    fs::remove_all(state_dir_);
  }

  // One turn of the app's menu thread: buttons, time, pointer samples, a camera frame
  // while the camera flow looks for the target, then the commands that came of them.
  void pump_once() {
    field::Menu& menu = *menu_;
    for (const gpio::ButtonEvent& e : button_inbox_.take()) {
      menu.on_button(e);
      if (e.action == gpio::Action::press) ++presses_[static_cast<std::size_t>(e.button)];
    }
    menu.on_tick(monotonic_ns());
    for (const field::PointerSample& s : sample_inbox_.take()) {
      field_->on_pointer(s, menu);
      run_commands();
    }
    if (menu.screen() == Screen::camera_capture) {
      auto frame = camera_->next(100'000'000);
      ASSERT_TRUE(frame) << frame.error().message;
      field_->on_camera_frame(frame->image, menu);
      ++frames_;
      if (!field_->target_corners().empty()) last_seen_frame_ = frames_;
    }
    run_commands();
    std::this_thread::sleep_for(2ms);
  }
  void run_commands() {
    for (auto c = menu_->take_commands(); !c.empty(); c = menu_->take_commands()) {
      for (const auto& command : c) log_.push_back(field::to_string(command));
      field_->carry_out(c, *menu_);
    }
  }
  bool pump_until(const std::function<bool()>& done, std::chrono::seconds timeout = 60s) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      pump_once();
      if (::testing::Test::HasFatalFailure()) return false;
      if (done()) return true;
    }
    return false;
  }
  void pump_for(std::chrono::milliseconds d) {
    const auto until = std::chrono::steady_clock::now() + d;
    pump_until([&] { return std::chrono::steady_clock::now() >= until; });
  }
  // A press of 80 ms with 5 ms of contact bounce on closing and on opening, handed to
  // the menu exactly once.
  void press(Button b) {
    const std::size_t i = static_cast<std::size_t>(b);
    const int before = presses_[i];
    chip_->play({{static_cast<unsigned>(i), 0.0, 80.0, 5.0, 0.25}});
    chip_->wait_until_played();
    ASSERT_TRUE(pump_until([&] { return presses_[i] > before; }, 10s)) << "the press never reached the menu";
    pump_for(60ms);
    EXPECT_EQ(presses_[i], before + 1) << "one press with bounce is one event";
  }
  void select(int item) {
    for (int i = 0; i < 20 && menu_->view().selected != item; ++i) press(Button::down);
    ASSERT_EQ(menu_->view().selected, item);
  }
  // On a verdict screen: waits past its guard, then says what it shows.
  std::string verdict_text() {
    EXPECT_TRUE(pump_until([&] { return menu_->screen() == Screen::verdict; }, 120s))
        << "no verdict; screen " << field::to_string(menu_->screen());
    pump_for(400ms);
    std::string text;
    for (const auto& line : menu_->view().body) text += line + "\n";
    return text;
  }

  void pivot_once() {
    script_->set([](double t) {
      const Transform R = rotation(57.3 * t, Vec3::UnitZ()) * rotation(22 + 12 * std::sin(1.3 * t), Vec3::UnitX());
      return translation(kPivotInTracker) * R * translation(-kTipInReceiver);
    });
    ASSERT_TRUE(pump_until([&] { return menu_->screen() == Screen::pointer_collecting; }, 20s));
  }

  fs::path state_dir_;
  std::shared_ptr<PointerScript> script_ = std::make_shared<PointerScript>();
  std::unique_ptr<hil::GpioChipEmulator> chip_;
  std::unique_ptr<hil::TrackerEmulator> tracker_;
  std::unique_ptr<hil::TargetCamera> camera_;
  std::unique_ptr<gpio::GpioButtons> buttons_;
  std::unique_ptr<tracker::TrackerStream> stream_;
  render::Scene scene_;
  Transform T_world_table_ = Transform::Identity();
  std::optional<field::FieldCalibration> field_;
  std::optional<field::Menu> menu_;
  runtime::Inbox<gpio::ButtonEvent> button_inbox_;
  runtime::Inbox<field::PointerSample> sample_inbox_;
  std::array<int, gpio::kButtonCount> presses_{};
  int frames_ = 0, last_seen_frame_ = -1;
  std::vector<std::string> log_;
};

// Where the board's centre should appear (pixel, at depth z) and how it is tilted.
Transform board_at(double u, double v, double z, double tilt_x_deg, double tilt_y_deg) {
  const Intrinsics k = target_camera_intrinsics();
  const Vec3 centre((u - k.cx) / k.fx * z, (v - k.cy) / k.fy * z, z);
  const Transform R = rotation(tilt_y_deg, Vec3::UnitY()) * rotation(tilt_x_deg, Vec3::UnitX());
  const Vec3 board_centre(4 * 0.025, 2.5 * 0.025, 0);  // of the 9x6 corners, 25 mm apart
  return translation(centre - R.linear() * board_centre) * R;
}

TEST_F(FieldRig, CameraFlowWithButtonsAndTheTargetCameraStoresTheIntrinsicsWithin1Percent) {
  press(Button::ok);  // opens the menu at "Calibrate camera"
  ASSERT_EQ(menu_->screen(), Screen::top);
  press(Button::ok);
  ASSERT_EQ(menu_->screen(), Screen::camera_capture);

  const std::vector<Transform> views = {
      board_at(170, 130, 0.5, 20, -20), board_at(470, 130, 0.5, 20, 20), board_at(170, 350, 0.5, -20, -20),
      board_at(470, 350, 0.5, -20, 20), board_at(320, 240, 0.55, 0, 30), board_at(320, 240, 0.55, 30, 0),
      board_at(320, 130, 0.5, -25, 0),  board_at(320, 350, 0.5, 25, 0),  board_at(170, 240, 0.5, 0, -30),
      board_at(470, 240, 0.5, 0, 30),   board_at(320, 240, 0.35, 15, 15), board_at(300, 260, 0.8, -15, 10)};
  std::vector<std::string> hints;
  for (std::size_t i = 0; i < views.size(); ++i) {
    camera_->set_pose(views[i]);
    const int from = frames_;
    ASSERT_TRUE(pump_until([&] { return last_seen_frame_ > from + 1; }, 30s)) << "view " << i << " never seen";
    hints.push_back(menu_->view().hint);
    press(Button::ok);
    ASSERT_TRUE(pump_until([&] { return menu_->view().hint == "View " + std::to_string(i + 1) + " captured"; }, 5s))
        << "view " << i << ": " << menu_->view().hint;
  }
  // Showing a view already kept is refused, not counted.
  camera_->set_pose(views.back());
  pump_for(200ms);
  press(Button::ok);
  pump_for(100ms);
  EXPECT_NE(menu_->view().hint.find("already kept"), std::string::npos) << menu_->view().hint;
  EXPECT_EQ(hints.front(), "Show the target at the top left") << "nothing covered yet: a corner first";

  ASSERT_FALSE(fs::exists(state_dir_ / "camera.json"));
  select(1);  // "Solve (10 views)"
  press(Button::ok);
  const std::string verdict = verdict_text();
  EXPECT_NE(verdict.find("good"), std::string::npos) << verdict;
  EXPECT_FALSE(fs::exists(state_dir_ / "camera.json")) << "nothing is saved before the technician accepts";
  press(Button::ok);
  ASSERT_TRUE(pump_until([&] { return fs::exists(state_dir_ / "camera.json"); }, 5s));

  auto store = StateStore::open(state_dir_);
  ASSERT_TRUE(store);
  auto stored = calib::load_camera(*store);
  ASSERT_TRUE(stored) << stored.error().message;
  const Intrinsics truth = target_camera_intrinsics();
  const Intrinsics& k = stored->intrinsics;
  auto doc = store->load(calib::kCameraState, "camera_calibration");
  ASSERT_TRUE(doc);
  std::printf("camera: fx %.2f fy %.2f cx %.2f cy %.2f (truth 600, 598, 326, 238), k1 %.4f k2 %.4f, 1 sigma %s; %s\n",
              k.fx, k.fy, k.cx, k.cy, k.distortion.k1, k.distortion.k2, doc->data["stddev"].dump().c_str(),
              verdict.c_str());
  EXPECT_NEAR(k.fx, truth.fx, 0.01 * truth.fx);
  EXPECT_NEAR(k.fy, truth.fy, 0.01 * truth.fy);
  EXPECT_NEAR(k.cx, truth.cx, 0.01 * truth.cx);
  EXPECT_NEAR(k.cy, truth.cy, 0.01 * truth.cy);
  EXPECT_EQ(stored->size.width, kTargetCameraSize.width);
}

TEST_F(FieldRig, PointerFlowRejectedChangesNothingThenAcceptedStoresTheTipWithin1mm) {
  press(Button::ok);
  select(place_of(TopItem::pointer));
  press(Button::ok);
  pivot_once();
  std::string verdict = verdict_text();
  EXPECT_NE(verdict.find("good"), std::string::npos) << verdict;
  press(Button::back);  // reject
  pump_for(200ms);
  EXPECT_FALSE(fs::exists(state_dir_ / "pointer.json")) << "a rejected result is never saved";
  EXPECT_EQ(menu_->screen(), Screen::top);

  script_->set(nullptr);  // the pointer back in its holder
  press(Button::ok);      // "Calibrate pointer" is still selected
  pivot_once();
  verdict = verdict_text();
  EXPECT_NE(verdict.find("good"), std::string::npos) << verdict;
  press(Button::ok);  // accept
  ASSERT_TRUE(pump_until([&] { return fs::exists(state_dir_ / "pointer.json"); }, 5s));
  auto store = StateStore::open(state_dir_);
  ASSERT_TRUE(store);
  auto tip = calib::load_pointer_tip(*store);
  ASSERT_TRUE(tip) << tip.error().message;
  const double error_mm = 1e3 * (*tip - kTipInReceiver).norm();
  std::printf("pointer: tip (%.3f, %.3f, %.3f) mm, %.3f mm from the truth; %s\n", 1e3 * tip->x(), 1e3 * tip->y(),
              1e3 * tip->z(), error_mm, verdict.c_str());
  EXPECT_LT(error_mm, 1.0);
}

TEST_F(FieldRig, RegistrationFlowTouchesTheTablesLandmarksAndStoresItsPoseWithin2mmAndHalfADegree) {
  // The flow refuses a touch whose newest pose was measured over 0.5 s before it (it may
  // be from before the tip got there). With the kernel's 64-report queue a slow reader
  // loses reports rather than falling seconds behind: the newest pose it has read is at
  // most 64 reports older than the newest sent (128 ms for a reader at 500 a second),
  // plus a stall, so this runs in a sanitizer build too.
  // Registration needs the pointer's calibration: without it the flow says so.
  press(Button::ok);
  select(place_of(TopItem::registration));
  press(Button::ok);
  pump_for(100ms);
  ASSERT_EQ(menu_->screen(), Screen::flow_error);
  EXPECT_NE(menu_->view().body.empty() ? std::string() : menu_->view().body.front(), "");
  press(Button::back);
  pump_for(100ms);

  // Calibrate the pointer through its flow first.
  select(place_of(TopItem::pointer));
  press(Button::ok);
  pivot_once();
  verdict_text();
  press(Button::ok);
  ASSERT_TRUE(pump_until([&] { return fs::exists(state_dir_ / "pointer.json"); }, 5s));

  select(place_of(TopItem::registration));
  press(Button::ok);
  ASSERT_TRUE(pump_until([&] { return menu_->screen() == Screen::registration_touch; }, 5s));
  const Transform T_tracker_world = scene_.rig->T_world_tracker.inverse();
  for (std::size_t i = 0; i < scene_.landmarks.size(); ++i) {
    // The pointer held on the landmark, each time at another angle.
    const double k = static_cast<double>(i);
    const Transform R = rotation(40.0 * k, Vec3::UnitZ()) * rotation(15.0 + 8.0 * k, Vec3::UnitX());
    const Vec3 landmark = scene_.landmarks[i].p_world;
    const TimeNs held_from = monotonic_ns();
    script_->set([=](double) { return T_tracker_world * translation(landmark) * R * translation(-kTipInReceiver); });
    // Held until 300 ms of the new pose has reached the host, and pressed while the
    // reader is less than 250 ms behind: the flow refuses a touch whose newest pose is
    // over 0.5 s old, and on a VM whose hypervisor takes its CPUs (40 % steal here) the
    // reader falls that far behind at times, as a technician would press OK again.
    ASSERT_TRUE(pump_until([&] {
      const TimeNs now = monotonic_ns();
      const auto newest = stream_->history(tracker::Receiver::pointer).latest(now, 60'000'000'000);
      return newest && newest->t_ns >= held_from + 300'000'000 && now - newest->t_ns < 250'000'000;
    }, 30s)) << "the held pose never reached the host less than 250 ms late";
    press(Button::ok);
  }
  const std::string verdict = verdict_text();
  EXPECT_NE(verdict.find("good"), std::string::npos) << verdict;
  EXPECT_EQ(menu_->view().overlay, field::Overlay::wireframe);
  ASSERT_TRUE(field_->proposed_object());
  EXPECT_FALSE(fs::exists(state_dir_ / "object.json"));
  press(Button::ok);
  ASSERT_TRUE(pump_until([&] { return fs::exists(state_dir_ / "object.json"); }, 5s));

  auto store = StateStore::open(state_dir_);
  ASSERT_TRUE(store);
  auto T = calib::load_transform(*store, calib::kObjectState);
  ASSERT_TRUE(T) << T.error().message;
  const double moved_mm = 1e3 * (T->translation() - T_world_table_.translation()).norm();
  const double turned_deg = angle_between(Quat(T->linear()), Quat(T_world_table_.linear())) / kDeg;
  std::printf("registration: %.3f mm and %.4f deg from the table's pose; %s\n", moved_mm, turned_deg, verdict.c_str());
  EXPECT_LT(moved_mm, 2.0);
  EXPECT_LT(turned_deg, 0.5);

  // "Save now" keeps the current set as the last good one; "Restore last good" puts it
  // back; a factory reset moves every document aside, the last good set included.
  const nlohmann::json pointer_before = payload(state_dir_ / "pointer.json");
  select(place_of(TopItem::data));
  press(Button::ok);
  press(Button::ok);  // "Save now"
  ASSERT_TRUE(pump_until([&] { return fs::exists(state_dir_ / "pointer-good.json"); }, 5s));
  EXPECT_TRUE(fs::exists(state_dir_ / "object-good.json"));
  select(1);  // "Restore last good"
  press(Button::ok);
  pump_for(100ms);
  EXPECT_EQ(menu_->view().hint, "Restored 2 calibration(s)");
  EXPECT_EQ(payload(state_dir_ / "pointer.json"), pointer_before);
  select(2);          // "Factory reset"
  press(Button::ok);
  select(1);          // "Yes"
  press(Button::ok);
  ASSERT_TRUE(pump_until([&] { return !fs::exists(state_dir_ / "pointer.json"); }, 5s));
  EXPECT_FALSE(fs::exists(state_dir_ / "object.json"));
  select(place_of(TopItem::data));
  press(Button::ok);
  select(1);  // "Restore last good"
  press(Button::ok);
  pump_for(200ms);
  EXPECT_FALSE(fs::exists(state_dir_ / "pointer.json")) << "a factory reset clears the last good set too";
  EXPECT_NE(menu_->view().hint.find("Restore failed"), std::string::npos) << menu_->view().hint;
  bool kept_aside = false;
  for (const auto& entry : fs::directory_iterator(state_dir_))
    if (entry.is_directory() && entry.path().filename().string().starts_with("factory-reset-"))
      kept_aside = payload(entry.path() / "pointer.json") == pointer_before;
  EXPECT_TRUE(kept_aside) << "a factory reset deletes nothing: it moves the documents aside";
}

}  // namespace
}  // namespace arkiosk
