#pragma once
// host/field: calibration in the field, at the box, with four buttons: the menu's
// state machine, its drawing over the video, the flows that run host/calib's solvers
// (the paper's Eq. 1-3) on the live camera and pointer and keep what is accepted in
// the state store, the calibration the appliance restores from that store, and
// last-good and factory reset. It reads no configuration and opens no device: the
// runtime (host/runtime) hands it frames, pointer samples and button events.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "arkiosk/calib/camera_calibration.hpp"
#include "arkiosk/calib/pivot.hpp"
#include "arkiosk/calib/point_registration.hpp"
#include "arkiosk/control/control.hpp"
#include "arkiosk/core/camera.hpp"
#include "arkiosk/core/enum_names.hpp"
#include "arkiosk/core/error.hpp"
#include "arkiosk/core/state_store.hpp"
#include "arkiosk/core/time.hpp"
#include "arkiosk/core/transform.hpp"
#include "arkiosk/core/video_frame.hpp"
#include "arkiosk/gpio/buttons.hpp"
#include "arkiosk/render/modes.hpp"
#include "arkiosk/render/scene.hpp"
#include "arkiosk/render/text_overlay.hpp"

namespace arkiosk::field {

// The field-calibration menu's state machine (issue 8): the box has no keyboard, so a
// technician calibrates it with four buttons (Up, Down, OK, Back) and a menu drawn over
// the video. This is the menu without its drawing: pure, single-threaded, no I/O, no
// clock (time comes in with the events), no logging, so every flow is unit-tested by
// feeding it events.
//
// In: button events (gpio/buttons.hpp) and what the flows (FieldCalibration, below)
// report (a target seen, a view captured, a solve's figures and verdict, ...). Out:
// MenuCommands for the runtime to carry out (take_commands()), and what to draw as a
// plain value (view()).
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
// its verdict screen), or the flows' own on_flow_failed(). Flow events that do not fit
// the screen shown (a late solve after a cancel, a sample during the countdown) are
// ignored.
//
// Verdict screens, one scheme for all three flows (no items to choose between):
//   good:         OK accepts (Accept: the flows save it atomically through the state store),
//                 Back rejects (Reject: nothing changes, nothing is saved)
//   an OK or Back pressed before the verdict appeared, or within 250 ms of it, is
//   ignored (the newest button or tick time marks its appearance: tick it each frame)
//   poor, failed: OK tries again (Reject, then Start of the same flow), Back rejects;
//                 a result over its quality gate is never offered for saving, as with
//                 the CLI's --save (docs/calibration.md)
//
// The flows:
//   camera        Start{camera}: the flows run the live target detection (Overlay::target)
//                 and reports on_target_seen() with a coverage hint. OK on "Capture view"
//                 sends CaptureView while a target is seen (otherwise a hint, nothing
//                 sent); the flows answer on_view_captured(views). With min_camera_views
//                 views, "Solve" is offered: Solve{camera}, then on_camera_solved().
//   pointer       Start{pointer} begins a countdown of countdown_s from the OK press's
//                 time, advanced by on_tick(now); at its end StartCollection, then
//                 on_pointer_sample(distinct, wanted) drives the progress bar. When enough
//                 distinct poses are in, Solve{pointer} goes out by itself; then
//                 on_pointer_solved().
//   registration  Start{registration}; the flows answer on_registration_started(names).
//                 Each landmark in turn: OK sends RecordLandmark{index}, the flows record
//                 the pointer's tip and confirms with on_landmark_touched(index); Back
//                 steps back one landmark (cancels at the first). After the last,
//                 Solve{registration}, then on_registration_solved(); its verdict screen
//                 shows the registered wireframe (Overlay::wireframe).
// Factory reset goes through a confirmation screen whose default is "No".
enum class Flow : std::uint8_t { camera, pointer, registration };
std::string_view to_string(Flow flow);  // "camera", "pointer", "registration"

// How the flows judged a solve. good: within its quality gate; poor: solved, but over the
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
// The top item a flow is started from; its screens are titled by its label.
TopItem top_item_of(Flow flow);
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
  flow_error,  // the flows could not go on with the flow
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
// large enough to read at 2 m on a 1080p screen; text the flows give (messages, hints,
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
  render::Occlusion occlusion = render::Occlusion::model;  // what the appliance runs at start
  render::OutputMode output = render::OutputMode::composite;
};

// What a robust solve left out: `count` of `of` (none when `of` is 0), and for the
// landmarks, which (indices into the registration's landmarks).
struct LeftOut {
  std::size_t count = 0, of = 0;
  std::vector<std::size_t> which;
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
  // `left_out`: the poses a robust solve rejected, and of how many (the verdict screen
  // says so before the technician accepts).
  void on_pointer_solved(double rms_m, Verdict verdict, std::string message = {}, LeftOut left_out = {});
  // The registration flow: the landmarks to touch, in order (none: it cannot go on).
  void on_registration_started(std::vector<std::string> landmarks);
  void on_landmark_touched(int index);
  // `left_out`: the landmarks a robust solve rejected ("Left out: 1 of 8 landmarks (knob)").
  void on_registration_solved(double fre_m, Verdict verdict, std::string message = {}, LeftOut left_out = {});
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
  // was given, in the clock the runtime ticks it with.
  TimeNs now() const { return now_; }
  std::optional<Flow> running() const { return flow_; }  // started and not yet ended
  render::Occlusion occlusion() const { return occlusion_; }
  render::OutputMode output() const { return output_; }

 private:
  explicit Menu(const MenuOptions& options);
  std::vector<std::string> items() const;
  void move(int step);
  void press_ok(TimeNs t_ns);
  void choose_top(TopItem item, TimeNs t_ns);
  void choose_data(int item);
  void view_flow(MenuView& v) const;      // a flow's screens but its verdict
  void view_verdict(MenuView& v) const;
  void view_status(MenuView& v) const;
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
  std::string left_out_;  // "Left out: 3 of 400 poses", or none
};

// Draws the field menu's view (MenuView, above) over the composite frame, with the
// renderer's text overlay: after Compositor::render, into its framebuffer(). It draws
// the text panel only; the view's Overlay (the target, the landmark, the wireframe) is
// the runtime's to draw through the compositor.
//
// Layout, for a 1080p screen read from 2 m (docs/menu.md, "Drawing"): every size scales
// with the frame's height, so 720p looks the same, only smaller. At 1080p capitals are
// 34 px high in the body and 46 px in the title, white on a dark panel about 85 %
// opaque; the selected item on a blue bar; then the body, the progress bar, the hint in
// amber and the button legend in grey. A menu is a panel in the frame's left column
// (never past 45 % of its width). A screen with an overlay (the target, the landmark,
// the wireframe) is a band along the bottom in two columns, never above the centre, so
// the objects being calibrated stay in view. Lines wider than their column wrap; a view
// too tall loses its last body lines, the last one kept ending in an ellipsis.
struct MenuDrawingOptions {
  std::filesystem::path font = render::default_font();            // the body, items, hint and legend
  std::filesystem::path title_font = render::default_bold_font();
};

class MenuDrawing {
 public:
  // Needs a current GLES 3 context; draws into frames of `size` (the compositor's).
  // Fails naming a font that does not load, or a frame too small to draw in.
  static Result<std::unique_ptr<MenuDrawing>> create(ImageSize size, const MenuDrawingOptions& options = {});

  // Draws `view` over what `framebuffer` holds (Compositor::framebuffer()). A closed
  // menu draws nothing.
  Status draw(const MenuView& view, unsigned framebuffer);

 private:
  MenuDrawing() = default;
  std::unique_ptr<render::TextOverlay> overlay_;
  std::size_t title_font_ = 0, body_font_ = 0;
  double unit_ = 1;  // pixels per pixel of a 1080p frame
};

// The menu's screen in the event stream (docs/events.md, menu_screen): the words the menu
// draws, sent whole each time they change, so that a test reads what the screen says
// from the events (tesseract on a snapshot only samples that the frame is legible).
// The appliance's one loop (host/runtime) keeps one, for `run` and `calibrate field` alike.
class MenuScreenEvents {
 public:
  // Emits menu_screen (screen, title, items, selected, body, hint, legend, frame) when
  // any of its text differs from the last one sent; the progress bar alone does not count.
  void on_view(const MenuView& view, std::uint64_t frame);

 private:
  std::optional<MenuView> last_;
};

// The calibration the appliance runs with, restored from the state store at start and
// after every accepted field calibration, with the scene's nominal values standing in
// for what was never calibrated. A kiosk must come up whatever the store holds: a
// missing or unreadable document is noted (and logged by the caller), never fatal.
//
//   intrinsics     the stored camera calibration when its image size is the camera's,
//                  else the scene's camera when its size is, else nominal (camera.hfov_deg)
//   tracker        the stored tracker_to_world, else the scene's rig, else identity
//   camera mount   the stored camera_mount, else the scene's rig; none: the camera is
//                  taken to stand at the scene's camera pose
//   pointer tip    the stored pointer calibration; none: manipulation is off
//   real objects   the scene's poses, with the stored object registration applied to
//                  the object it names (or world.object)
//
// A document that is there but unusable (truncated, corrupt, invalid values) is set
// aside and its last good version put back (StateStore::set_aside), and that is loaded
// instead; each time this happens it is an incident, for the log and the screen. A
// document refused for its permissions is left where it is.
struct CalibrationState {
  Intrinsics intrinsics;
  Transform T_world_tracker = Transform::Identity();
  std::optional<Transform> T_rcv_camera;  // the camera's receiver to the camera
  std::optional<Vec3> tip_in_receiver;    // the pointer's tip
  std::vector<Transform> T_world_real;    // one per scene.real, in its order
  // One line per item, where it came from: "camera: stored (RMS 0.12 px)",
  // "pointer: not calibrated (manipulation off)", ...
  std::vector<std::string> notes;
  // The same for programs (the event stream): item -> "stored", "scene" (the scene's
  // camera, rig or poses), "nominal" (intrinsics), "world" (the tracker's frame is the
  // world's) or "none" (no pointer; no camera mount).
  nlohmann::json sources = nlohmann::json::object();
  bool all_stored = false;  // every item came from the store
  struct Incident {
    std::string log;     // "camera.json was unusable (why): set aside as ...; ... put back"
    std::string screen;  // "camera.json was unusable: set aside, its last good version in use"
  };
  std::vector<Incident> incidents;  // one per document set aside
};

// `object` is the real object a stored registration without a name belongs to (empty:
// the scene's first).
CalibrationState restore_calibration(const StateStore& store, const render::Scene& scene, ImageSize camera_size,
                                     double nominal_hfov_deg, const std::string& object);

// The nominal pinhole for an uncalibrated camera: this horizontal field of view, square
// pixels, the principal point at the image centre.
Intrinsics nominal_intrinsics(ImageSize size, double hfov_deg);

// The menu's calibration flows (issue 8): it carries out the menu's
// commands with the live camera frames and pointer samples, runs host/calib's solvers,
// answers the menu with each flow's events, and keeps what the technician accepts in the
// state store.
//
//   camera        each frame: chessboard detection (calib::detect_target) and a hint
//                 for the part of the image no captured view has covered yet; OK keeps
//                 the view (not when every corner is within same_view_px of a view
//                 already kept: the target was not moved); Solve runs
//                 calib::calibrate_planar.
//   pointer       after the countdown, every pointer sample taken after it with a tracker fix whose
//                 orientation differs by distinct_deg from every pose kept so far is
//                 kept (holding still adds nothing); at pivot_poses poses the menu asks
//                 for the solve, calib::calibrate_pivot.
//   registration  the landmarks of the object's model, one by one: OK records the
//                 pointer's tip in the world (the stored pointer tip, carried by the
//                 newest pointer pose, through T_world_tracker), averaged over the
//                 touch window up to the newest sample (none when the tracker has sent
//                 nothing for 0.5 s); Solve runs calib::register_points (Eq. 3).
//
// Accept saves the result through the state store (atomic: a power cut during the save
// leaves the previous document whole); Reject drops it and changes nothing on disk.
// "Save now" copies the current documents to a last-good set, "Restore last good" puts
// that set back, and a factory reset moves every document into a dated folder under
// the store (nothing is deleted). Each says how it went through the menu's notice.
//
// Single-threaded: call everything from the runtime's loop thread. The solves run in the
// call (a camera solve takes up to a second here), so no flow event can arrive late for
// a run the menu has already cancelled.
using control::PointerSample;  // the pointer receiver's sample (control/control.hpp)

struct ModelLandmark {
  std::string name;
  Vec3 p_model = Vec3::Zero();  // in the object model's own frame
};

struct FieldCalibrationSetup {
  std::filesystem::path state_dir;
  // camera
  calib::TargetSpec target;
  calib::CameraCalibrationOptions camera;
  double same_view_px = 10.0;     // a view whose corners all moved less than this is a repeat
  // pointer
  calib::PivotOptions pivot;
  int pivot_poses = 60;           // distinct poses to collect, >= pivot.min_poses
  double distinct_deg = 3.0;      // from every pose kept so far
  // registration (T_world_model of one real object)
  std::string object;             // its name, for messages
  std::vector<ModelLandmark> landmarks;
  calib::PointRegistrationOptions registration;
  Transform T_world_tracker = Transform::Identity();  // the tracker's registration in the room
  double touch_window_s = 0.1;    // the tip is averaged over the samples this long before OK
};

class FieldCalibration {
 public:
  // Opens the store. Fails (invalid_argument) on pivot_poses below the pivot's minimum,
  // distinct_deg outside (0, 90), a non-positive touch window or same-view distance, or
  // a bad target spec; and with the store's own error.
  static Result<FieldCalibration> create(FieldCalibrationSetup setup);

  // Carries out the commands this class owns (flows, save, restore, reset) and answers
  // the menu; the others (drop, occlusion, output, exit) are the caller's and are skipped.
  void carry_out(std::span<const MenuCommand> commands, Menu& menu);
  // The newest camera frame: during the camera flow, detection and its hint.
  void on_camera_frame(const VideoFrame& frame, Menu& menu);
  // Every pointer sample from the tracker, in time order.
  void on_pointer(const PointerSample& sample, Menu& menu);

  // For the overlays: the target's corners in the newest frame (pixels; empty when none
  // was found or no camera flow runs), and the object's pose awaiting the verdict.
  const std::vector<Vec2>& target_corners() const { return corners_; }
  std::optional<Transform> proposed_object() const;
  const StateStore& store() const { return store_; }
  // The status screen's calibration ages, from the stored documents' save times
  // (none where there is no readable document).
  void fill_ages(MenuStatus& status) const;

 private:
  FieldCalibration(FieldCalibrationSetup setup, StateStore store)
      : setup_(std::move(setup)), store_(std::move(store)) {}
  void start(Flow flow, Menu& menu);
  void capture_view(Menu& menu);
  void solve(Flow flow, Menu& menu);
  void record_landmark(int index, Menu& menu);
  void accept(Flow flow, Menu& menu);
  void save_last_good(Menu& menu);
  void restore_last_good(Menu& menu);
  void factory_reset(Menu& menu);
  std::string coverage_hint() const;

  FieldCalibrationSetup setup_;
  StateStore store_;
  std::optional<Flow> flow_;
  // camera
  std::optional<calib::Detection> seen_;
  std::vector<calib::CalibrationView> views_;
  ImageSize view_size_;
  std::vector<Vec2> corners_;
  std::optional<calib::CameraCalibration> camera_result_;
  // pointer
  bool collecting_ = false;
  TimeNs collection_start_ns_ = 0;   // samples taken before it are not collected
  std::vector<Transform> poses_;
  std::optional<calib::PivotResult> pointer_result_;
  // registration
  std::optional<Vec3> tip_;           // the stored pointer calibration, read at Start
  std::vector<PointerSample> recent_; // the touch window's samples
  std::vector<Vec3> touched_;         // per landmark, in the world
  std::optional<calib::PointRegistration> registration_result_;
};

}  // namespace arkiosk::field
