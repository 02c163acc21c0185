#pragma once
// The field-calibration menu's state machine (issue 8): the box has no keyboard, so a
// technician calibrates it with four buttons (Up, Down, OK, Back) and a menu drawn over
// the video. This is the menu without its drawing: pure, single-threaded, no I/O, no
// clock (time comes in with the events), no logging, so every flow is unit-tested by
// feeding it events.
//
// In: button events (gpio/buttons.hpp) and what the app's flows report (a target seen,
// a view captured, a solve's figures and verdict, ...). Out: MenuCommands for the app
// to carry out (take_commands()), and what to draw as a plain value (view()).
//
// Buttons, everywhere:
//   Up/Down   move the selection, wrapping (press and auto-repeat; OK/Back repeats are ignored)
//   OK        enters or confirms the selected item (press only)
//   Back      goes up one level, or cancels the running flow (press)
//   Back held (long_press) returns to the top menu from anywhere, cancelling the flow
//   releases, and long presses of the other buttons, are ignored
// The menu starts closed; OK opens it at the top. Back at the top closes it (ExitMenu).
//
// A flow (camera, pointer, registration) begins with Start{flow} and ends with exactly
// one of Stop{flow} (cancelled before its verdict), Accept{flow} or Reject{flow} (on
// its verdict screen), or the app's own on_flow_failed(). Flow events that do not fit
// the screen shown (a late solve after a cancel, a sample during the countdown) are
// ignored.
//
// Verdict screens, one scheme for all three flows (no items to choose between):
//   good:         OK accepts (Accept: the app saves it atomically through the state store),
//                 Back rejects (Reject: nothing changes, nothing is saved)
//   an OK or Back pressed before the verdict appeared, or within 250 ms of it, is
//   ignored (the newest button or tick time marks its appearance: tick it each frame)
//   poor, failed: OK tries again (Reject, then Start of the same flow), Back rejects;
//                 a result over its quality gate is never offered for saving, as with
//                 the CLI's --save (docs/calibration.md)
//
// The flows:
//   camera        Start{camera}: the app runs the live target detection (Overlay::target)
//                 and reports on_target_seen() with a coverage hint. OK on "Capture view"
//                 sends CaptureView while a target is seen (otherwise a hint, nothing
//                 sent); the app answers on_view_captured(views). With min_camera_views
//                 views, "Solve" is offered: Solve{camera}, then on_camera_solved().
//   pointer       Start{pointer} begins a countdown of countdown_s from the OK press's
//                 time, advanced by on_tick(now); at its end StartCollection, then
//                 on_pointer_sample(distinct, wanted) drives the progress bar. When enough
//                 distinct poses are in, Solve{pointer} goes out by itself; then
//                 on_pointer_solved().
//   registration  Start{registration}; the app answers on_registration_started(names).
//                 Each landmark in turn: OK sends RecordLandmark{index}, the app records
//                 the pointer's tip and confirms with on_landmark_touched(index); Back
//                 steps back one landmark (cancels at the first). After the last,
//                 Solve{registration}, then on_registration_solved(); its verdict screen
//                 shows the registered wireframe (Overlay::wireframe).
// Factory reset goes through a confirmation screen whose default is "No".
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "arkiosk/core/enum_names.hpp"
#include "arkiosk/core/error.hpp"
#include "arkiosk/core/time.hpp"
#include "arkiosk/gpio/buttons.hpp"
#include "arkiosk/render/modes.hpp"

namespace arkiosk::app {

enum class Flow : std::uint8_t { camera, pointer, registration };
std::string_view to_string(Flow flow);  // "camera", "pointer", "registration"

// How the app judged a solve. good: within its quality gate; poor: solved, but over the
// gate (error too high, too little rotation, ...); failed: no solution.
enum class Verdict : std::uint8_t { good, poor, failed };
std::string_view to_string(Verdict verdict);

// The occlusion and output screens offer the renderer's modes (render/modes.hpp), in
// their table's order, by their labels.

// The top menu's items, in the order it shows them (the table's). A script or a test
// reaches one by its place (place_of), never by a count of its own.
enum class TopItem : std::uint8_t { camera, pointer, registration, drop, occlusion, output, status, data, close };
inline constexpr EnumName<TopItem> kTopItemNames[] = {
    {TopItem::camera, "camera", "Calibrate camera"},
    {TopItem::pointer, "pointer", "Calibrate pointer"},
    {TopItem::registration, "registration", "Register object"},
    {TopItem::drop, "drop", "Drop objects"},
    {TopItem::occlusion, "occlusion", "Occlusion"},
    {TopItem::output, "output", "Output"},
    {TopItem::status, "status", "Status"},
    {TopItem::data, "data", "Calibration data"},
    {TopItem::close, "close", "Close menu"},
};
constexpr std::span<const EnumName<TopItem>> enum_names(TopItem) { return kTopItemNames; }
using arkiosk::place_of;  // an item's place in its screen's list: Down presses from the first

// The commands, one small struct each.
namespace menu {
struct Start { Flow flow; bool operator==(const Start&) const = default; };
struct Stop { Flow flow; bool operator==(const Stop&) const = default; };  // cancelled before its verdict
struct CaptureView { bool operator==(const CaptureView&) const = default; };
struct Solve { Flow flow; bool operator==(const Solve&) const = default; };
struct StartCollection { bool operator==(const StartCollection&) const = default; };  // pointer: the countdown ended
struct RecordLandmark { int index; bool operator==(const RecordLandmark&) const = default; };  // from 0
struct Accept { Flow flow; bool operator==(const Accept&) const = default; };  // save it, atomically
struct Reject { Flow flow; bool operator==(const Reject&) const = default; };  // drop it; change nothing
struct DropObjects { bool operator==(const DropObjects&) const = default; };   // let go under gravity
struct SetOcclusion { render::Occlusion mode; bool operator==(const SetOcclusion&) const = default; };
struct SetOutput { render::OutputMode mode; bool operator==(const SetOutput&) const = default; };
struct SaveCalibration { bool operator==(const SaveCalibration&) const = default; };
struct RestoreLastGood { bool operator==(const RestoreLastGood&) const = default; };
struct FactoryReset { bool operator==(const FactoryReset&) const = default; };  // confirmed
struct ExitMenu { bool operator==(const ExitMenu&) const = default; };
}  // namespace menu

using MenuCommand =
    std::variant<menu::Start, menu::Stop, menu::CaptureView, menu::Solve, menu::StartCollection,
                 menu::RecordLandmark, menu::Accept, menu::Reject, menu::DropObjects, menu::SetOcclusion,
                 menu::SetOutput, menu::SaveCalibration, menu::RestoreLastGood, menu::FactoryReset, menu::ExitMenu>;
// For logs and test messages: "start camera", "record landmark 2", "set output luma".
std::string to_string(const MenuCommand& command);

enum class Screen : std::uint8_t {
  closed,  // nothing to draw
  top,
  camera_capture, camera_solving,
  pointer_countdown, pointer_collecting, pointer_solving,
  registration_loading, registration_touch, registration_solving,
  verdict,     // of the flow that ran: figures, accept or reject
  flow_error,  // the app could not go on with the flow
  occlusion, output, status, calibration_data, confirm_reset,
};
std::string_view to_string(Screen screen);

// What the renderer draws over the video besides the menu's text.
enum class Overlay : std::uint8_t {
  none,
  target,     // the camera flow's live target detection
  landmark,   // the landmark to touch (MenuView::landmark) on the object's model
  wireframe,  // the registered object's wireframe, on the registration's verdict
};

// The menu's own lines keep within this many characters, so the renderer can draw them
// large enough to read at 2 m on a 1080p screen; text the app gives (messages, hints,
// landmark names) may be longer and is the renderer's to wrap.
inline constexpr std::size_t kMenuLineChars = 42;

struct MenuView {
  Screen screen = Screen::closed;
  std::string title;
  std::vector<std::string> items;
  int selected = -1;                // into items; -1 without items
  std::vector<std::string> body;    // e.g. "RMS 0.41 px: good"
  std::optional<double> progress;   // 0..1: the pointer's countdown and collection, the landmarks
  std::string hint;                 // empty: none
  std::string legend;               // e.g. "OK: capture  Back: cancel"
  Overlay overlay = Overlay::none;
  int landmark = -1;                // Overlay::landmark: which one, from 0
};

// A snapshot for the status screen. Ages are since the calibration was saved; none:
// there is none.
struct MenuStatus {
  double tracker_hz = 0;
  std::uint64_t tracker_drops = 0;
  double camera_fps = 0;
  double render_fps = 0;
  double loop_jitter_p99_us = 0, loop_jitter_max_us = 0;  // as core's JitterStats
  std::optional<double> camera_age_s, pointer_age_s, registration_age_s;
};

struct MenuOptions {
  int min_camera_views = 3;   // views before "Solve" is offered, >= 1
  double countdown_s = 3.0;   // before the pointer's collection, 0..60 (0: none)
  render::Occlusion occlusion = render::Occlusion::model;  // what the app runs at start
  render::OutputMode output = render::OutputMode::composite;
};

class Menu {
 public:
  // Fails (invalid_argument), naming the option, on min_camera_views < 1 or a countdown
  // that is not a finite number of seconds from 0 to 60.
  static Result<Menu> create(const MenuOptions& options = {});

  void on_button(const gpio::ButtonEvent& event);
  void on_tick(TimeNs now);  // CLOCK_MONOTONIC, as the buttons' times

  // The camera flow. `hint`: where the target is still needed ("Tilt the board left").
  void on_target_seen(bool seen, std::string hint = {});
  void on_view_captured(int views);  // views kept so far
  void on_camera_solved(double rms_px, Verdict verdict, std::string message = {});
  // The pointer flow: distinct poses accepted so far, of those wanted.
  void on_pointer_sample(int distinct, int wanted);
  void on_pointer_solved(double rms_m, Verdict verdict, std::string message = {});
  // The registration flow: the landmarks to touch, in order (none: it cannot go on).
  void on_registration_started(std::vector<std::string> landmarks);
  void on_landmark_touched(int index);
  void on_registration_solved(double fre_m, Verdict verdict, std::string message = {});
  // The app ended the flow itself (no camera, no tracker fix, ...): an error screen, no command.
  void on_flow_failed(Flow flow, std::string message);

  void on_status(const MenuStatus& status);
  // How a command went ("Saved", "Restore failed: no good calibration"), shown as the
  // hint until the next button press.
  void on_notice(std::string text);

  std::vector<MenuCommand> take_commands();  // in order; clears them
  MenuView view() const;

  Screen screen() const { return screen_; }
  // The newest time it has seen (from buttons and ticks): when a command it just gave
  // was given, in the clock the app ticks it with.
  TimeNs now() const { return now_; }
  std::optional<Flow> running() const { return flow_; }  // started and not yet ended
  render::Occlusion occlusion() const { return occlusion_; }
  render::OutputMode output() const { return output_; }

 private:
  explicit Menu(const MenuOptions& options);
  std::vector<std::string> items() const;
  void move(int step);
  void press_ok(TimeNs t_ns);
  void press_back();
  void to_top();
  void start(Flow flow, TimeNs t_ns);
  void cancel_flow();
  void end_flow(MenuCommand command, std::string notice);
  void show_verdict(Flow flow, double figure, Verdict verdict, std::string message);
  void emit(MenuCommand command) { commands_.push_back(command); }

  MenuOptions options_;
  Screen screen_ = Screen::closed;
  int selected_ = 0;
  int top_selected_ = 0;  // where to come back to at the top
  std::optional<Flow> flow_;
  std::vector<MenuCommand> commands_;
  std::string notice_;
  render::Occlusion occlusion_;
  render::OutputMode output_;
  std::optional<MenuStatus> status_;
  TimeNs now_ = 0;                // the newest time seen, from buttons and ticks
  TimeNs verdict_shown_at_ = 0;
  // camera
  bool target_seen_ = false;
  std::string coverage_hint_;
  int views_ = 0;
  // pointer
  TimeNs countdown_start_ = 0;
  int distinct_ = 0, wanted_ = 0;
  // registration
  std::vector<std::string> landmarks_;
  int step_ = 0;
  // verdict and error
  Flow shown_flow_ = Flow::camera;
  Verdict verdict_ = Verdict::failed;
  double figure_ = 0;
  std::string message_;
};

}  // namespace arkiosk::app
