// The field menu's state machine (issue 8), driven like the box: button presses (with
// their releases, auto-repeats and long presses as the debouncer sends them) and the
// app's flow events, checking the commands it emits and the view it gives at each step.
// Each flow end to end (camera, pointer, registration), with its cancel, reject and
// retry paths; navigation; the settings screens; the status figures; the factory reset's
// confirmation. Last, random walks that check the rules every flow must keep: a flow's
// Start is ended by exactly one Stop, Accept or Reject, and Accept only ever answers a
// good verdict on screen.
#include "arkiosk/field/field.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <ostream>
#include <random>
#include <string>
#include <type_traits>
#include <vector>

namespace arkiosk::field {
namespace menu {
// Readable failures ("accept camera"): gtest prints a variant's alternative with this,
// found through the alternatives' namespace.
template <class C>
  requires(std::is_constructible_v<MenuCommand, C> && !std::is_same_v<C, MenuCommand>)
void PrintTo(const C& command, std::ostream* os) {
  *os << to_string(MenuCommand{command});
}
}  // namespace menu

namespace {

using gpio::Action;
using gpio::Button;
using Commands = std::vector<MenuCommand>;

constexpr TimeNs kMs = 1'000'000;
constexpr TimeNs kS = 1000 * kMs;

// The top menu's items, as the header's order.
// The top items' places, from the menu model.
namespace top {
const int camera = place_of(TopItem::camera), pointer = place_of(TopItem::pointer),
          registration = place_of(TopItem::registration), drop = place_of(TopItem::drop),
          occlusion = place_of(TopItem::occlusion), output = place_of(TopItem::output),
          status = place_of(TopItem::status), data = place_of(TopItem::data), close = place_of(TopItem::close);
}

// The menu and a clock for the buttons' times.
struct Kiosk {
  explicit Kiosk(const MenuOptions& options = {}) : menu(*Menu::create(options)) {}

  Commands event(Button b, Action a) {
    menu.on_button({b, a, t});
    return menu.take_commands();
  }
  // A short press and its release, a little after the last one.
  Commands press(Button b) {
    t += 300 * kMs;
    menu.on_button({b, Action::press, t});
    t += 80 * kMs;
    menu.on_button({b, Action::release, t});
    return menu.take_commands();
  }
  // Back held: the press, the long press a second later, the release (the debouncer's order).
  Commands hold_back() {
    t += 300 * kMs;
    menu.on_button({Button::back, Action::press, t});
    t += 1000 * kMs;
    menu.on_button({Button::back, Action::long_press, t});
    t += 200 * kMs;
    menu.on_button({Button::back, Action::release, t});
    return menu.take_commands();
  }
  // From the top menu: Down to `item` (nothing emitted on the way), then OK.
  Commands choose(int item) {
    for (int i = 0; i < 20 && menu.view().selected != item; ++i) EXPECT_TRUE(press(Button::down).empty());
    EXPECT_EQ(menu.view().selected, item);
    return press(Button::ok);
  }
  Commands take() { return menu.take_commands(); }
  MenuView view() const { return menu.view(); }

  Menu menu;
  TimeNs t = 5000 * kS;
};

// Out-of-range reads give "" or -1, so a wrong screen fails the check instead of crashing.
std::string line(const MenuView& v, std::size_t i) { return i < v.body.size() ? v.body[i] : ""; }
std::string item(const MenuView& v, int i) {
  return i >= 0 && static_cast<std::size_t>(i) < v.items.size() ? v.items[static_cast<std::size_t>(i)] : "";
}
double progress(const MenuView& v) { return v.progress.value_or(-1.0); }

Kiosk open_kiosk(const MenuOptions& options = {}) {
  Kiosk k(options);
  EXPECT_TRUE(k.press(Button::ok).empty());
  EXPECT_EQ(k.view().screen, Screen::top);
  return k;
}

// Into the camera flow with `views` views captured.
void capture_views(Kiosk& k, int views) {
  k.menu.on_target_seen(true, "Tilt the board left");
  for (int i = 1; i <= views; ++i) {
    ASSERT_EQ(k.view().selected, 0);
    ASSERT_EQ(k.press(Button::ok), Commands{menu::CaptureView{}});
    k.menu.on_view_captured(i);
  }
}

TEST(Menu, CreateRefusesBadOptionsNamingThem) {
  MenuOptions o;
  o.min_camera_views = 0;
  auto m = Menu::create(o);
  ASSERT_FALSE(m);
  EXPECT_EQ(m.error().code, Errc::invalid_argument);
  EXPECT_NE(m.error().message.find("min_camera_views"), std::string::npos);
  for (double bad : {-1.0, 61.0, std::nan("")}) {
    MenuOptions c;
    c.countdown_s = bad;
    auto n = Menu::create(c);
    ASSERT_FALSE(n) << bad;
    EXPECT_NE(n.error().message.find("countdown_s"), std::string::npos);
  }
  EXPECT_TRUE(Menu::create({}));
}

TEST(Menu, StartsClosedAndOnlyOkOpensIt) {
  Kiosk k;
  EXPECT_EQ(k.view().screen, Screen::closed);
  EXPECT_TRUE(k.view().title.empty());
  EXPECT_TRUE(k.view().items.empty());
  for (Button b : {Button::up, Button::down, Button::back}) {
    EXPECT_TRUE(k.press(b).empty());
    EXPECT_EQ(k.view().screen, Screen::closed);
  }
  EXPECT_TRUE(k.event(Button::ok, Action::long_press).empty());
  EXPECT_EQ(k.view().screen, Screen::closed);
  EXPECT_TRUE(k.press(Button::ok).empty());
  const MenuView v = k.view();
  EXPECT_EQ(v.screen, Screen::top);
  EXPECT_EQ(v.title, "Menu");
  EXPECT_EQ(v.items, (std::vector<std::string>{"Calibrate camera", "Calibrate pointer", "Register object",
                                               "Drop objects", "Occlusion: Model", "Output: Composite", "Status",
                                               "Calibration data", "Close menu"}));
  EXPECT_EQ(v.selected, 0);
  EXPECT_EQ(v.legend, "Up/Down: choose  OK: select  Back: close");
}

TEST(Menu, UpAndDownWrapAndRepeatsMoveToo) {
  Kiosk k = open_kiosk();
  EXPECT_TRUE(k.press(Button::up).empty());
  EXPECT_EQ(k.view().selected, top::close) << "Up from the first wraps to the last";
  EXPECT_TRUE(k.press(Button::down).empty());
  EXPECT_EQ(k.view().selected, 0) << "Down from the last wraps to the first";
  k.event(Button::down, Action::press);
  k.event(Button::down, Action::repeat);
  k.event(Button::down, Action::repeat);
  EXPECT_EQ(k.view().selected, 3);
  k.event(Button::down, Action::release);
  k.event(Button::down, Action::long_press);
  EXPECT_EQ(k.view().selected, 3) << "releases and long presses do not move";
  k.event(Button::up, Action::repeat);
  EXPECT_EQ(k.view().selected, 2);
  // OK's auto-repeat does not enter a second time.
  EXPECT_TRUE(k.event(Button::ok, Action::repeat).empty());
  EXPECT_EQ(k.view().screen, Screen::top);
}

TEST(Menu, BackGoesUpOneLevelAndClosesAtTheTop) {
  Kiosk k = open_kiosk();
  EXPECT_TRUE(k.choose(top::data).empty());
  EXPECT_EQ(k.view().screen, Screen::calibration_data);
  EXPECT_EQ(k.view().items, (std::vector<std::string>{"Save now", "Restore last good", "Factory reset"}));
  EXPECT_EQ(k.view().legend, "Up/Down: choose  OK: select  Back: return");
  k.press(Button::up);  // wraps to "Factory reset"
  EXPECT_TRUE(k.press(Button::ok).empty());
  EXPECT_EQ(k.view().screen, Screen::confirm_reset);
  EXPECT_TRUE(k.press(Button::back).empty());
  EXPECT_EQ(k.view().screen, Screen::calibration_data);
  EXPECT_EQ(k.view().selected, 2) << "back on the item it came from";
  EXPECT_TRUE(k.press(Button::back).empty());
  EXPECT_EQ(k.view().screen, Screen::top);
  EXPECT_EQ(k.view().selected, top::data);
  EXPECT_EQ(k.press(Button::back), Commands{menu::ExitMenu{}});
  EXPECT_EQ(k.view().screen, Screen::closed);
}

TEST(Menu, HoldingBackReturnsToTheTopFromAnywhere) {
  Kiosk k = open_kiosk();
  k.choose(top::data);
  k.press(Button::up);
  k.press(Button::ok);
  ASSERT_EQ(k.view().screen, Screen::confirm_reset);
  EXPECT_TRUE(k.hold_back().empty());
  EXPECT_EQ(k.view().screen, Screen::top) << "two levels in one hold";
  EXPECT_EQ(k.view().selected, top::data);
  EXPECT_TRUE(k.event(Button::back, Action::long_press).empty()) << "at the top it does nothing";
  EXPECT_EQ(k.view().screen, Screen::top);
}

TEST(Menu, HoldingBackCancelsARunningFlowWithOneStop) {
  // Registration at its second landmark: the press steps back, the long press cancels.
  Kiosk k = open_kiosk();
  EXPECT_EQ(k.choose(top::registration), Commands{menu::Start{Flow::registration}});
  k.menu.on_registration_started({"corner 1", "corner 2", "corner 3"});
  EXPECT_EQ(k.press(Button::ok), Commands{menu::RecordLandmark{0}});
  k.menu.on_landmark_touched(0);
  EXPECT_EQ(k.view().landmark, 1);
  EXPECT_EQ(k.hold_back(), Commands{menu::Stop{Flow::registration}});
  EXPECT_EQ(k.view().screen, Screen::top);
  EXPECT_EQ(k.view().selected, top::registration);
  EXPECT_EQ(k.view().hint, "Registration cancelled: nothing changed");
  EXPECT_FALSE(k.menu.running());

  // A long press alone (its press lost) cancels the camera flow too.
  EXPECT_EQ(k.choose(top::camera), Commands{menu::Start{Flow::camera}});
  EXPECT_EQ(k.event(Button::back, Action::long_press), Commands{menu::Stop{Flow::camera}});
  EXPECT_EQ(k.view().screen, Screen::top);

  // On a verdict screen it rejects: the result is dropped, not saved.
  k.choose(top::camera);
  k.take();
  capture_views(k, 3);
  k.press(Button::down);
  EXPECT_EQ(k.press(Button::ok), Commands{menu::Solve{Flow::camera}});
  k.menu.on_camera_solved(0.3, Verdict::good);
  ASSERT_EQ(k.view().screen, Screen::verdict);
  EXPECT_EQ(k.event(Button::back, Action::long_press), Commands{menu::Reject{Flow::camera}});
  EXPECT_FALSE(k.menu.running());
}

TEST(Menu, CameraFlowCapturesOnlyWithATargetSolvesAndAccepts) {
  Kiosk k = open_kiosk();
  EXPECT_EQ(k.choose(top::camera), Commands{menu::Start{Flow::camera}});
  EXPECT_EQ(k.menu.running(), Flow::camera);
  MenuView v = k.view();
  EXPECT_EQ(v.screen, Screen::camera_capture);
  EXPECT_EQ(v.title, "Calibrate camera");
  EXPECT_EQ(v.overlay, Overlay::target);
  EXPECT_EQ(v.items, std::vector<std::string>{"Capture view"});
  EXPECT_EQ(v.body, (std::vector<std::string>{"Views: 0 of 3 needed", "Target: not in view"}));
  EXPECT_EQ(v.hint, "Show the target to the camera");
  EXPECT_EQ(v.legend, "OK: capture  Back: cancel");
  EXPECT_FALSE(v.progress);

  // No target: OK captures nothing and says why.
  EXPECT_TRUE(k.press(Button::ok).empty());
  EXPECT_EQ(k.view().hint, "No target in view: nothing captured");

  k.menu.on_target_seen(true, "Cover the left edge");
  v = k.view();
  EXPECT_EQ(line(v, 1), "Target: in view");
  EXPECT_EQ(v.hint, "Cover the left edge");
  EXPECT_EQ(k.press(Button::ok), Commands{menu::CaptureView{}});
  k.menu.on_view_captured(1);
  EXPECT_EQ(line(k.view(), 0), "Views: 1 of 3 needed");
  EXPECT_EQ(k.view().hint, "View 1 captured");
  k.menu.on_target_seen(false);
  EXPECT_TRUE(k.press(Button::ok).empty()) << "the target left the view";
  k.menu.on_target_seen(true, "Tilt the board");
  EXPECT_EQ(k.press(Button::ok), Commands{menu::CaptureView{}});
  k.menu.on_view_captured(2);
  EXPECT_EQ(k.view().items.size(), 1u) << "no Solve under the minimum of views";
  EXPECT_EQ(k.press(Button::ok), Commands{menu::CaptureView{}});
  k.menu.on_view_captured(3);
  v = k.view();
  EXPECT_EQ(v.items, (std::vector<std::string>{"Capture view", "Solve (3 views)"}));
  EXPECT_EQ(v.selected, 0);
  EXPECT_EQ(line(v, 0), "Views: 3");
  EXPECT_EQ(v.legend, "Up/Down: choose  OK: select  Back: cancel");

  k.press(Button::down);
  EXPECT_EQ(k.view().selected, 1);
  EXPECT_EQ(k.press(Button::ok), Commands{menu::Solve{Flow::camera}});
  v = k.view();
  EXPECT_EQ(v.screen, Screen::camera_solving);
  EXPECT_EQ(v.body, std::vector<std::string>{"Solving with 3 views"});
  EXPECT_EQ(v.legend, "Back: cancel");
  EXPECT_TRUE(k.press(Button::ok).empty()) << "OK does nothing while it solves";

  k.menu.on_camera_solved(0.412, Verdict::good, "over 3 views, 162 points");
  v = k.view();
  EXPECT_EQ(v.screen, Screen::verdict);
  EXPECT_EQ(v.title, "Calibrate camera");
  EXPECT_EQ(v.body, (std::vector<std::string>{"RMS 0.41 px: good", "over 3 views, 162 points"}));
  EXPECT_EQ(v.legend, "OK: accept  Back: reject");
  EXPECT_TRUE(v.items.empty());
  EXPECT_TRUE(k.press(Button::up).empty());
  EXPECT_EQ(k.view().screen, Screen::verdict) << "Up/Down choose nothing here";

  EXPECT_EQ(k.press(Button::ok), Commands{menu::Accept{Flow::camera}});
  v = k.view();
  EXPECT_EQ(v.screen, Screen::top);
  EXPECT_EQ(v.selected, top::camera);
  EXPECT_EQ(v.hint, "Saving the camera calibration");
  EXPECT_FALSE(k.menu.running());
  k.menu.on_notice("Saved");
  EXPECT_EQ(k.view().hint, "Saved") << "the app says how the save went";
  k.press(Button::down);
  EXPECT_EQ(k.view().hint, "") << "a notice lasts until the next press";
}

TEST(Menu, ARejectedCameraResultSendsNoAcceptAndNoSave) {
  Kiosk k = open_kiosk();
  k.choose(top::camera);
  k.take();
  capture_views(k, 3);
  k.press(Button::down);
  k.press(Button::ok);
  k.menu.on_camera_solved(0.35, Verdict::good);
  const Commands rejected = k.press(Button::back);
  EXPECT_EQ(rejected, Commands{menu::Reject{Flow::camera}});
  EXPECT_EQ(k.view().screen, Screen::top);
  EXPECT_EQ(k.view().hint, "Camera rejected: nothing changed");
  EXPECT_FALSE(k.menu.running());
}

TEST(Menu, APoorCameraResultCannotBeAcceptedOkTriesAgain) {
  MenuOptions o;
  o.min_camera_views = 2;
  Kiosk k = open_kiosk(o);
  k.choose(top::camera);
  k.take();
  capture_views(k, 2);
  EXPECT_EQ(k.view().items.size(), 2u) << "the minimum is an option";
  k.press(Button::down);
  k.press(Button::ok);
  k.menu.on_camera_solved(2.345, Verdict::poor, "error too high");
  MenuView v = k.view();
  EXPECT_EQ(v.body,
            (std::vector<std::string>{"RMS 2.35 px: poor", "error too high", "Over the quality limit: try again"}));
  EXPECT_EQ(v.legend, "OK: try again  Back: reject");
  EXPECT_EQ(k.press(Button::ok), (Commands{menu::Reject{Flow::camera}, menu::Start{Flow::camera}}));
  v = k.view();
  ASSERT_EQ(v.screen, Screen::camera_capture);
  EXPECT_EQ(line(v, 0), "Views: 0 of 2 needed") << "a fresh start";
  EXPECT_EQ(k.menu.running(), Flow::camera);
}

TEST(Menu, ASolveThatArrivesAfterACancelIsIgnored) {
  Kiosk k = open_kiosk();
  k.choose(top::camera);
  k.take();
  capture_views(k, 3);
  k.press(Button::down);
  EXPECT_EQ(k.press(Button::ok), Commands{menu::Solve{Flow::camera}});
  EXPECT_EQ(k.press(Button::back), Commands{menu::Stop{Flow::camera}});
  EXPECT_EQ(k.view().hint, "Camera cancelled: nothing changed");
  k.menu.on_camera_solved(0.3, Verdict::good);
  k.menu.on_view_captured(4);
  EXPECT_EQ(k.view().screen, Screen::top);
  EXPECT_TRUE(k.take().empty());
  EXPECT_TRUE(k.press(Button::ok) == Commands{menu::Start{Flow::camera}}) << "OK on the top item starts anew";
}

TEST(Menu, PointerFlowCountsDownOnTicksCollectsAndSolvesByItself) {
  MenuOptions o;
  o.countdown_s = 3;
  Kiosk k = open_kiosk(o);
  k.press(Button::down);
  k.t += 300 * kMs;
  const TimeNs t0 = k.t;  // the OK press's time starts the countdown
  EXPECT_EQ(k.event(Button::ok, Action::press), Commands{menu::Start{Flow::pointer}});
  MenuView v = k.view();
  EXPECT_EQ(v.screen, Screen::pointer_countdown);
  EXPECT_EQ(v.title, "Calibrate pointer");
  EXPECT_EQ(v.body, (std::vector<std::string>{"Put the tip in the divot", "Starting in 3"}));
  ASSERT_TRUE(v.progress);
  EXPECT_DOUBLE_EQ(progress(v), 0.0);
  EXPECT_EQ(v.legend, "Back: cancel");

  k.menu.on_tick(t0 + 1 * kS);
  v = k.view();
  EXPECT_EQ(line(v, 1), "Starting in 2");
  EXPECT_NEAR(progress(v), 1.0 / 3, 1e-12);
  k.menu.on_pointer_sample(5, 40);  // too early: ignored
  k.menu.on_tick(t0 + 2500 * kMs);
  v = k.view();
  EXPECT_EQ(line(v, 1), "Starting in 1");
  EXPECT_NEAR(progress(v), 2.5 / 3, 1e-12);
  k.menu.on_tick(t0 + 2 * kS);  // a tick out of order does not wind it back
  EXPECT_NEAR(progress(k.view()), 2.5 / 3, 1e-12);
  EXPECT_TRUE(k.take().empty());
  k.menu.on_tick(t0 + 3 * kS - 1);
  EXPECT_TRUE(k.take().empty()) << "not a nanosecond early";
  k.menu.on_tick(t0 + 3 * kS);
  EXPECT_EQ(k.take(), Commands{menu::StartCollection{}});
  v = k.view();
  EXPECT_EQ(v.screen, Screen::pointer_collecting);
  EXPECT_EQ(v.body, (std::vector<std::string>{"Pivot the pointer about its tip", "Poses: 0"}));
  EXPECT_DOUBLE_EQ(progress(v), 0.0);
  k.menu.on_tick(t0 + 4 * kS);
  EXPECT_TRUE(k.take().empty()) << "one StartCollection only";

  k.menu.on_pointer_sample(10, 40);
  v = k.view();
  EXPECT_EQ(line(v, 1), "Poses: 10 of 40");
  EXPECT_DOUBLE_EQ(progress(v), 0.25);
  k.menu.on_pointer_sample(39, 40);
  EXPECT_DOUBLE_EQ(progress(k.view()), 39.0 / 40);
  EXPECT_TRUE(k.take().empty());
  k.menu.on_pointer_sample(40, 40);
  EXPECT_EQ(k.take(), Commands{menu::Solve{Flow::pointer}});
  v = k.view();
  EXPECT_EQ(v.screen, Screen::pointer_solving);
  EXPECT_EQ(v.body, std::vector<std::string>{"Solving with 40 poses"});
  k.menu.on_pointer_sample(41, 40);
  EXPECT_TRUE(k.take().empty()) << "one Solve only";

  k.t = t0 + 4 * kS;  // the buttons' clock is the ticks' clock
  k.menu.on_pointer_solved(0.00062, Verdict::good, "41 of 41 poses kept");
  v = k.view();
  EXPECT_EQ(v.screen, Screen::verdict);
  EXPECT_EQ(v.body, (std::vector<std::string>{"Error 0.62 mm: good", "41 of 41 poses kept"}));
  EXPECT_EQ(k.press(Button::ok), Commands{menu::Accept{Flow::pointer}});
  EXPECT_EQ(k.view().selected, top::pointer);
  EXPECT_EQ(k.view().hint, "Saving the pointer calibration");
}

TEST(Menu, ARobustPointerSolveSaysHowManyPosesItLeftOutBeforeTheAccept) {
  MenuOptions o;
  o.countdown_s = 0;
  Kiosk k = open_kiosk(o);
  k.choose(top::pointer);
  k.menu.on_pointer_sample(400, 400);
  k.take();
  k.menu.on_pointer_solved(0.00041, Verdict::good, "ok: RMS 0.41 mm", {100, 400, {}});
  const MenuView v = k.view();
  EXPECT_EQ(v.screen, Screen::verdict);
  EXPECT_EQ(v.body, (std::vector<std::string>{"Error 0.41 mm: good", "Left out: 100 of 400 poses", "ok: RMS 0.41 mm"}));
  EXPECT_EQ(v.legend, "OK: accept  Back: reject");
}

TEST(Menu, ARobustRegistrationNamesTheLandmarksItLeftOutBeforeTheAccept) {
  Kiosk k = open_kiosk();
  k.choose(top::registration);
  const std::vector<std::string> names = {"a", "b", "knob", "d", "e", "foot", "g", "h"};
  k.menu.on_registration_started(names);
  for (int i = 0; i < 8; ++i) {
    k.press(Button::ok);
    k.menu.on_landmark_touched(i);
  }
  k.take();
  k.menu.on_registration_solved(0.0004, Verdict::good, "ok: FRE 0.40 mm", {2, 8, {2, 5}});
  const MenuView v = k.view();
  EXPECT_EQ(v.screen, Screen::verdict);
  EXPECT_EQ(v.body, (std::vector<std::string>{"FRE 0.40 mm: good", "Left out: 2 of 8 landmarks (knob, foot)",
                                              "ok: FRE 0.40 mm"}));
  EXPECT_EQ(v.legend, "OK: accept  Back: reject");
  k.press(Button::back);  // rejected: the next solve starts with no such line
  k.choose(top::registration);
  k.menu.on_registration_started({"a", "b", "c"});
  for (int i = 0; i < 3; ++i) {
    k.press(Button::ok);
    k.menu.on_landmark_touched(i);
  }
  k.menu.on_registration_solved(0.0004, Verdict::good, "ok");
  EXPECT_EQ(k.view().body, (std::vector<std::string>{"FRE 0.40 mm: good", "ok"}));
}

TEST(Menu, PointerCountdownOfZeroCollectsAtOnceAndBackCancelsIt) {
  MenuOptions o;
  o.countdown_s = 0;
  Kiosk k = open_kiosk(o);
  EXPECT_EQ(k.choose(top::pointer), (Commands{menu::Start{Flow::pointer}, menu::StartCollection{}}));
  EXPECT_EQ(k.view().screen, Screen::pointer_collecting);
  k.menu.on_pointer_sample(3, 30);
  EXPECT_EQ(k.press(Button::back), Commands{menu::Stop{Flow::pointer}});
  EXPECT_EQ(k.view().screen, Screen::top);
  k.menu.on_pointer_sample(30, 30);
  EXPECT_TRUE(k.take().empty()) << "samples after the cancel are ignored";
}

TEST(Menu, AFailedPointerSolveShowsWhyAndCanOnlyBeRejected) {
  MenuOptions o;
  o.countdown_s = 0;
  Kiosk k = open_kiosk(o);
  k.choose(top::pointer);
  k.menu.on_pointer_sample(20, 20);
  k.take();
  k.menu.on_pointer_solved(std::nan(""), Verdict::failed, "the poses do not pivot about one point");
  const MenuView v = k.view();
  EXPECT_EQ(v.body, (std::vector<std::string>{"Solve failed", "the poses do not pivot about one point"}));
  EXPECT_EQ(v.legend, "OK: try again  Back: reject");
  EXPECT_EQ(k.press(Button::back), Commands{menu::Reject{Flow::pointer}});
  EXPECT_EQ(k.view().hint, "Pointer rejected: nothing changed");
}

TEST(Menu, RegistrationTouchesEachLandmarkStepsBackAndSolves) {
  Kiosk k = open_kiosk();
  EXPECT_EQ(k.choose(top::registration), Commands{menu::Start{Flow::registration}});
  MenuView v = k.view();
  EXPECT_EQ(v.screen, Screen::registration_loading);
  EXPECT_EQ(v.body, std::vector<std::string>{"Loading the landmarks"});
  EXPECT_TRUE(k.press(Button::ok).empty());

  k.menu.on_registration_started({"table top corner 1", "table top corner 2", "table top corner 3", "leg foot"});
  v = k.view();
  EXPECT_EQ(v.screen, Screen::registration_touch);
  EXPECT_EQ(v.title, "Register object");
  EXPECT_EQ(v.body, std::vector<std::string>{"Touch landmark 1 of 4: table top corner 1"});
  EXPECT_EQ(v.overlay, Overlay::landmark);
  EXPECT_EQ(v.landmark, 0);
  EXPECT_DOUBLE_EQ(progress(v), 0.0);
  EXPECT_EQ(v.legend, "OK: record  Back: cancel");

  EXPECT_EQ(k.press(Button::ok), Commands{menu::RecordLandmark{0}});
  EXPECT_EQ(k.view().landmark, 0) << "it moves on when the app confirms the touch";
  k.menu.on_landmark_touched(0);
  v = k.view();
  EXPECT_EQ(line(v, 0), "Touch landmark 2 of 4: table top corner 2");
  EXPECT_EQ(v.hint, "Landmark 1 recorded");
  EXPECT_DOUBLE_EQ(progress(v), 0.25);
  EXPECT_EQ(v.legend, "OK: record  Back: previous");
  k.menu.on_landmark_touched(0);  // a repeated answer
  EXPECT_EQ(k.view().landmark, 1);

  EXPECT_EQ(k.press(Button::ok), Commands{menu::RecordLandmark{1}});
  k.menu.on_landmark_touched(1);
  EXPECT_EQ(k.view().landmark, 2);
  EXPECT_TRUE(k.press(Button::back).empty()) << "stepping back sends nothing; a new touch overwrites";
  v = k.view();
  EXPECT_EQ(v.landmark, 1);
  EXPECT_EQ(line(v, 0), "Touch landmark 2 of 4: table top corner 2");
  EXPECT_EQ(k.menu.running(), Flow::registration);
  EXPECT_EQ(k.press(Button::ok), Commands{menu::RecordLandmark{1}});
  k.menu.on_landmark_touched(1);
  EXPECT_EQ(k.press(Button::ok), Commands{menu::RecordLandmark{2}});
  k.menu.on_landmark_touched(2);
  EXPECT_EQ(line(k.view(), 0), "Touch landmark 4 of 4: leg foot");
  EXPECT_EQ(k.press(Button::ok), Commands{menu::RecordLandmark{3}});
  k.menu.on_landmark_touched(3);
  EXPECT_EQ(k.take(), Commands{menu::Solve{Flow::registration}}) << "after the last, it solves";
  v = k.view();
  EXPECT_EQ(v.screen, Screen::registration_solving);
  EXPECT_EQ(v.body, std::vector<std::string>{"Solving with 4 landmarks"});

  k.menu.on_registration_solved(0.0013, Verdict::good, "TRE at the seat 1.8 mm");
  v = k.view();
  EXPECT_EQ(v.screen, Screen::verdict);
  EXPECT_EQ(v.title, "Register object");
  EXPECT_EQ(v.body, (std::vector<std::string>{"FRE 1.30 mm: good", "TRE at the seat 1.8 mm"}));
  EXPECT_EQ(v.overlay, Overlay::wireframe);
  EXPECT_EQ(k.press(Button::ok), Commands{menu::Accept{Flow::registration}});
  EXPECT_EQ(k.view().hint, "Saving the registration");
}

TEST(Menu, BackAtTheFirstLandmarkCancelsTheRegistration) {
  Kiosk k = open_kiosk();
  k.choose(top::registration);
  k.menu.on_registration_started({"a", "b", "c"});
  k.take();
  EXPECT_EQ(k.press(Button::back), Commands{menu::Stop{Flow::registration}});
  EXPECT_EQ(k.view().screen, Screen::top);
}

TEST(Menu, RegistrationWithoutLandmarksStopsAndSaysSo) {
  Kiosk k = open_kiosk();
  k.choose(top::registration);
  k.take();
  k.menu.on_registration_started({});
  EXPECT_EQ(k.take(), Commands{menu::Stop{Flow::registration}});
  const MenuView v = k.view();
  EXPECT_EQ(v.screen, Screen::flow_error);
  EXPECT_EQ(line(v, 1), "This object has no landmarks to touch");
  EXPECT_FALSE(k.menu.running());
  EXPECT_TRUE(k.press(Button::ok).empty());
  EXPECT_EQ(k.view().screen, Screen::top);
}

TEST(Menu, AFlowTheAppEndedShowsItsErrorAndSendsNothing) {
  Kiosk k = open_kiosk();
  k.choose(top::camera);
  k.take();
  k.menu.on_flow_failed(Flow::pointer, "not this one");
  EXPECT_EQ(k.view().screen, Screen::camera_capture);
  k.menu.on_flow_failed(Flow::camera, "no camera: /dev/video0 is gone");
  const MenuView v = k.view();
  EXPECT_EQ(v.screen, Screen::flow_error);
  EXPECT_EQ(v.title, "Calibrate camera");
  EXPECT_EQ(v.body, (std::vector<std::string>{"Could not go on:", "no camera: /dev/video0 is gone"}));
  EXPECT_EQ(v.legend, "OK: close");
  EXPECT_FALSE(k.menu.running());
  EXPECT_TRUE(k.press(Button::back).empty()) << "the app ended it: no Stop";
  EXPECT_EQ(k.view().screen, Screen::top);
}

TEST(Menu, FactoryResetNeedsAConfirmationThatDefaultsToNo) {
  Kiosk k = open_kiosk();
  k.choose(top::data);
  k.press(Button::down);
  k.press(Button::down);
  EXPECT_TRUE(k.press(Button::ok).empty());
  MenuView v = k.view();
  EXPECT_EQ(v.screen, Screen::confirm_reset);
  EXPECT_EQ(v.title, "Factory reset?");
  EXPECT_EQ(v.items, (std::vector<std::string>{"No", "Yes"}));
  EXPECT_EQ(v.selected, 0);
  EXPECT_TRUE(k.press(Button::ok).empty()) << "OK at once says No";
  EXPECT_EQ(k.view().screen, Screen::calibration_data);
  EXPECT_EQ(k.view().hint, "Nothing was reset");

  EXPECT_TRUE(k.press(Button::ok).empty());
  EXPECT_EQ(k.view().selected, 0) << "No again on every visit";
  k.press(Button::up);  // wraps to Yes
  EXPECT_EQ(k.view().selected, 1);
  EXPECT_EQ(k.press(Button::ok), Commands{menu::FactoryReset{}});
  EXPECT_EQ(k.view().screen, Screen::top);
}

TEST(Menu, SaveAndRestoreGoStraightOut) {
  Kiosk k = open_kiosk();
  k.choose(top::data);
  EXPECT_EQ(k.press(Button::ok), Commands{menu::SaveCalibration{}});
  EXPECT_EQ(k.view().hint, "Saving the calibration");
  k.press(Button::down);
  EXPECT_EQ(k.press(Button::ok), Commands{menu::RestoreLastGood{}});
  EXPECT_EQ(k.view().screen, Screen::calibration_data);
  k.menu.on_notice("No good calibration to restore");
  EXPECT_EQ(k.view().hint, "No good calibration to restore");
}

TEST(Menu, OcclusionAndOutputChoicesSendTheirCommands) {
  MenuOptions o;
  o.output = render::OutputMode::luma_key;
  Kiosk k = open_kiosk(o);
  EXPECT_EQ(item(k.view(), top::output), "Output: Luma key") << "starts from what the app runs";

  EXPECT_TRUE(k.choose(top::occlusion).empty());
  MenuView v = k.view();
  EXPECT_EQ(v.screen, Screen::occlusion);
  EXPECT_EQ(v.items, (std::vector<std::string>{"Model", "Depth", "Off"}));
  EXPECT_EQ(v.selected, 0);
  k.press(Button::down);
  EXPECT_EQ(k.press(Button::ok), Commands{menu::SetOcclusion{render::Occlusion::depth}});
  v = k.view();
  EXPECT_EQ(v.screen, Screen::top);
  EXPECT_EQ(item(v, top::occlusion), "Occlusion: Depth");
  EXPECT_EQ(v.hint, "Occlusion: Depth");
  EXPECT_EQ(k.menu.occlusion(), render::Occlusion::depth);
  k.press(Button::ok);
  EXPECT_EQ(k.view().selected, 1) << "the current choice is selected";
  EXPECT_TRUE(k.press(Button::back).empty()) << "Back changes nothing";
  k.press(Button::ok);
  k.press(Button::up);
  k.press(Button::up);
  EXPECT_EQ(k.press(Button::ok), Commands{menu::SetOcclusion{render::Occlusion::none}});

  EXPECT_TRUE(k.choose(top::output).empty());
  v = k.view();
  EXPECT_EQ(v.items, (std::vector<std::string>{"Composite", "Luma key", "Alpha key", "Depth view"}));
  EXPECT_EQ(v.selected, 1);
  k.press(Button::down);
  EXPECT_EQ(k.press(Button::ok), Commands{menu::SetOutput{render::OutputMode::alpha_key}});
  EXPECT_EQ(item(k.view(), top::output), "Output: Alpha key");
  k.press(Button::ok);
  k.press(Button::down);
  EXPECT_EQ(k.press(Button::ok), Commands{menu::SetOutput{render::OutputMode::depth_view}}) << "the depth view too";
  EXPECT_EQ(item(k.view(), top::output), "Output: Depth view");
  k.press(Button::ok);
  k.press(Button::down);
  EXPECT_EQ(k.press(Button::ok), Commands{menu::SetOutput{render::OutputMode::composite}}) << "wraps";
}

TEST(Menu, DropAndCloseAreOnePress) {
  Kiosk k = open_kiosk();
  EXPECT_EQ(k.choose(top::drop), Commands{menu::DropObjects{}});
  EXPECT_EQ(k.view().screen, Screen::top);
  EXPECT_EQ(k.view().hint, "Dropping the objects");
  EXPECT_EQ(k.choose(top::close), Commands{menu::ExitMenu{}});
  EXPECT_EQ(k.view().screen, Screen::closed);
  k.press(Button::ok);
  EXPECT_EQ(k.view().selected, 0) << "it opens at the top of the list";
}

TEST(Menu, StatusShowsTheFiguresGiven) {
  Kiosk k = open_kiosk();
  EXPECT_TRUE(k.choose(top::status).empty());
  MenuView v = k.view();
  EXPECT_EQ(v.title, "Status");
  EXPECT_EQ(v.body, std::vector<std::string>{"Waiting for the figures"});
  EXPECT_EQ(v.legend, "Back: return");
  MenuStatus s;
  s.tracker_hz = 239.6;
  s.tracker_drops = 3;
  s.camera_fps = 29.97;
  s.render_fps = 60.0;
  s.loop_jitter_p99_us = 12.4;
  s.loop_jitter_max_us = 81;
  s.camera_age_s = 3 * 86400.0 + 100;
  s.pointer_age_s = 300;
  k.menu.on_status(s);
  v = k.view();
  EXPECT_EQ(v.body, (std::vector<std::string>{"Tracker 240 Hz, 3 dropped", "Camera 30.0 fps", "Render 60.0 fps",
                                              "Loop jitter 12 us, max 81 us", "Camera calibrated 3 d ago",
                                              "Pointer calibrated 5 min ago", "Object: none saved"}));
  s.camera_age_s = 45;
  s.registration_age_s = 5 * 3600.0;
  k.menu.on_status(s);
  v = k.view();
  EXPECT_EQ(line(v, 4), "Camera calibrated 45 s ago");
  EXPECT_EQ(line(v, 6), "Object registered 5 h ago");
  EXPECT_TRUE(k.press(Button::back).empty());
  EXPECT_EQ(k.view().selected, top::status);
}

TEST(Menu, CommandsReadForLogs) {
  EXPECT_EQ(to_string(MenuCommand{menu::Start{Flow::camera}}), "start camera");
  EXPECT_EQ(to_string(MenuCommand{menu::RecordLandmark{2}}), "record landmark 2");
  EXPECT_EQ(to_string(MenuCommand{menu::SetOutput{render::OutputMode::luma_key}}), "set output luma")
      << "by the configuration's name";
  EXPECT_EQ(to_string(MenuCommand{menu::Reject{Flow::registration}}), "reject registration");
  EXPECT_EQ(to_string(Screen::confirm_reset), "confirm_reset");
}

// Random button presses and flow events, thousands of steps, checking after each one:
//  - a Start comes only when no flow runs; Stop, Accept and Reject end the one that runs;
//  - a flow's own commands (capture, solve, collection, landmarks) come only while it runs;
//  - Accept comes only from OK on a good verdict's screen, so nothing poor or failed is saved;
//  - the menu's own text keeps within kMenuLineChars (the app's texts here are short).
TEST(Menu, AnOkPressedBeforeTheVerdictAppearedDoesNotAcceptIt) {
  Kiosk k = open_kiosk();
  k.choose(top::camera);
  k.take();
  capture_views(k, 3);
  k.press(Button::down);
  EXPECT_EQ(k.press(Button::ok), Commands{menu::Solve{Flow::camera}});
  const TimeNs second_press = k.t - 40 * kMs;  // a double press on "Solve", delivered late
  k.menu.on_tick(k.t + 100 * kMs);              // the frame on which the verdict appears
  k.menu.on_camera_solved(0.3, Verdict::good);
  EXPECT_EQ(k.event(Button::ok, Action::press), Commands{}) << "(at the release's time)";
  k.menu.on_button({Button::ok, Action::press, second_press});
  EXPECT_TRUE(k.take().empty());
  k.menu.on_button({Button::back, Action::press, k.t + 200 * kMs});  // 100 ms after it appeared
  EXPECT_TRUE(k.take().empty());
  EXPECT_EQ(k.view().screen, Screen::verdict);
  k.t += 300 * kMs;
  EXPECT_EQ(k.press(Button::ok), Commands{menu::Accept{Flow::camera}}) << "seen, then pressed (500 ms after)";
}

TEST(Menu, RandomWalksKeepEveryFlowBracketedAndSaveOnlyGoodResults) {
  for (unsigned seed : {1u, 2u, 3u, 4u, 5u}) {
    SCOPED_TRACE(seed);
    std::mt19937 rng(seed);
    MenuOptions o;
    o.min_camera_views = 2;
    o.countdown_s = 1;
    Kiosk k(o);
    std::optional<Flow> open;  // what the commands say runs
    int accepts = 0, ends = 0, verdicts_seen = 0;
    int captures = 0;  // the app's count of camera views
    for (int step = 0; step < 4000; ++step) {
      const MenuView before = k.view();
      const bool good_verdict_shown = before.screen == Screen::verdict && before.legend == "OK: accept  Back: reject";
      // Half the time the app answers what the screen waits for, so the flows get to
      // their verdicts; the rest is buttons and events at random, fitting or not.
      const int r = static_cast<int>(rng() % 32);
      bool ok_pressed = false;
      Commands out;
      const Verdict verdicts[] = {Verdict::good, Verdict::poor, Verdict::failed};
      const Verdict verdict = verdicts[rng() % 3];
      if (r >= 22) {
        switch (before.screen) {
          case Screen::camera_capture:
            k.menu.on_target_seen(true, "h");
            k.menu.on_view_captured(captures);
            break;
          case Screen::camera_solving: k.menu.on_camera_solved(0.5, verdict, "m"); break;
          case Screen::pointer_countdown: k.t += 400 * kMs; k.menu.on_tick(k.t); break;
          case Screen::pointer_collecting: k.menu.on_pointer_sample(static_cast<int>(rng() % 6), 5); break;
          case Screen::pointer_solving: k.menu.on_pointer_solved(0.001, verdict, "m"); break;
          case Screen::registration_loading: k.menu.on_registration_started({"a", "b", "c"}); break;
          case Screen::registration_touch: k.menu.on_landmark_touched(before.landmark); break;
          case Screen::registration_solving: k.menu.on_registration_solved(0.002, verdict, "m"); break;
          default: out = k.press(Button::ok); ok_pressed = true; break;
        }
      }
      switch (r) {
        case 0: case 1: out = k.press(Button::up); break;
        case 2: case 3: out = k.press(Button::down); break;
        case 4: case 5: case 6: out = k.press(Button::ok); ok_pressed = true; break;
        case 7: out = k.press(Button::back); break;
        case 8: out = k.hold_back(); break;
        case 9: out = k.event(Button::down, Action::repeat); break;
        case 10: k.menu.on_target_seen(rng() % 2 == 0, "h"); break;
        case 11: k.menu.on_view_captured(static_cast<int>(rng() % 4)); break;
        case 12: k.menu.on_camera_solved(0.5, verdict, "m"); break;
        case 13: k.t += 500 * kMs; k.menu.on_tick(k.t); break;
        case 14: k.menu.on_pointer_sample(static_cast<int>(rng() % 6), 5); break;
        case 15: k.menu.on_pointer_solved(0.001, verdict, "m"); break;
        case 16: k.menu.on_registration_started(rng() % 4 == 0 ? std::vector<std::string>{}
                                                                : std::vector<std::string>{"a", "b", "c"}); break;
        case 17: case 18: k.menu.on_landmark_touched(static_cast<int>(rng() % 3)); break;
        case 19: k.menu.on_registration_solved(0.002, verdict, "m"); break;
        case 20: k.menu.on_flow_failed(static_cast<Flow>(rng() % 3), "m"); break;
        case 21: k.menu.on_status({}); break;
        default: break;
      }
      if (r == 20 && open && !k.menu.running()) open.reset();  // the app ended it itself
      const Commands late = k.take();
      out.insert(out.end(), late.begin(), late.end());
      for (const MenuCommand& c : out) {
        SCOPED_TRACE(to_string(c));
        if (const auto* s = std::get_if<menu::Start>(&c)) {
          ASSERT_FALSE(open) << "a Start while " << to_string(*open) << " runs";
          open = s->flow;
          captures = 0;
        } else if (const auto* p = std::get_if<menu::Stop>(&c)) {
          ASSERT_EQ(open, p->flow);
          open.reset();
          ++ends;
        } else if (const auto* a = std::get_if<menu::Accept>(&c)) {
          ASSERT_EQ(open, a->flow);
          ASSERT_TRUE(ok_pressed && good_verdict_shown) << "Accept without OK on a good verdict";
          open.reset();
          ++accepts;
          ++ends;
        } else if (const auto* j = std::get_if<menu::Reject>(&c)) {
          ASSERT_EQ(open, j->flow);
          open.reset();
          ++ends;
        } else if (std::holds_alternative<menu::CaptureView>(c)) {
          ASSERT_EQ(open, Flow::camera);
          ++captures;
        } else if (std::holds_alternative<menu::StartCollection>(c)) {
          ASSERT_EQ(open, Flow::pointer);
        } else if (std::holds_alternative<menu::RecordLandmark>(c)) {
          ASSERT_EQ(open, Flow::registration);
        } else if (const auto* v = std::get_if<menu::Solve>(&c)) {
          ASSERT_EQ(open, v->flow);
        }
      }
      ASSERT_EQ(k.menu.running(), open) << "step " << step;
      const MenuView v = k.view();
      if (v.screen == Screen::verdict && before.screen != Screen::verdict) ++verdicts_seen;
      if (v.selected >= 0) {
        ASSERT_LT(v.selected, static_cast<int>(v.items.size()));
      }
      for (const auto* lines : {&v.items, &v.body})
        for (const auto& line : *lines) ASSERT_LE(line.size(), kMenuLineChars) << line;
      ASSERT_LE(v.title.size(), kMenuLineChars);
      ASSERT_LE(v.legend.size(), kMenuLineChars) << v.legend;
      ASSERT_LE(v.hint.size(), kMenuLineChars) << v.hint;
      if (v.progress) {
        ASSERT_TRUE(*v.progress >= 0 && *v.progress <= 1);
      }
    }
    EXPECT_GT(ends, 10) << "the walk went through flows";
    EXPECT_GT(verdicts_seen, 10) << "reached verdicts";
    EXPECT_GT(accepts, 0) << "and accepted some";
  }
}

}  // namespace
}  // namespace arkiosk::field
