#pragma once
// The app's side of the menu's calibration flows (issue 8): it carries out the menu's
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
// Single-threaded: call everything from the app's menu thread. The solves run in the
// call (a camera solve takes up to a second here), so no flow event can arrive late for
// a run the menu has already cancelled.
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "arkiosk/control/control.hpp"
#include "arkiosk/app/menu.hpp"
#include "arkiosk/calib/camera_calibration.hpp"
#include "arkiosk/calib/pivot.hpp"
#include "arkiosk/calib/point_registration.hpp"
#include "arkiosk/core/state_store.hpp"
#include "arkiosk/core/video_frame.hpp"

namespace arkiosk::app {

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

}  // namespace arkiosk::app
