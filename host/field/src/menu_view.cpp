// What the menu shows (Menu::view): a plain value for the drawing and the event stream.
#include "arkiosk/field/field.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace arkiosk::field {
namespace {

constexpr const char* kChoose = "Up/Down: choose  OK: select  Back: return";

// A flow's screens are titled as its top item.
std::string_view title_of(Flow flow) { return label_of(top_item_of(flow)); }

// The flow a flow's screen (but its verdict and error) belongs to.
Flow flow_of(Screen screen) {
  switch (screen) {
    case Screen::pointer_countdown:
    case Screen::pointer_collecting:
    case Screen::pointer_solving: return Flow::pointer;
    case Screen::registration_loading:
    case Screen::registration_touch:
    case Screen::registration_solving: return Flow::registration;
    default: return Flow::camera;
  }
}

double fraction(double done, double of) { return of > 0 ? std::clamp(done / of, 0.0, 1.0) : 0.0; }

// "45 s", "12 min", "5 h", "3 d": coarse, as a technician reads it.
std::string age_text(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  if (s < 90) return fmt::format("{:.0f} s", s);
  if (s < 90 * 60) return fmt::format("{:.0f} min", s / 60);
  if (s < 36 * 3600) return fmt::format("{:.0f} h", s / 3600);
  return fmt::format("{:.0f} d", s / 86400);
}

std::string age_line(std::string_view what, std::string_view done, const std::optional<double>& age_s) {
  if (!age_s) return fmt::format("{}: none saved", what);
  return fmt::format("{} {} {} ago", what, done, age_text(*age_s));
}

}  // namespace

MenuView Menu::view() const {
  MenuView v;
  v.screen = screen_;
  if (screen_ == Screen::closed) return v;
  v.items = items();
  if (!v.items.empty()) v.selected = std::clamp(selected_, 0, static_cast<int>(v.items.size()) - 1);
  v.legend = kChoose;
  switch (screen_) {
    case Screen::top:
      v.title = "Menu";
      v.legend = "Up/Down: choose  OK: select  Back: close";
      break;
    case Screen::verdict: view_verdict(v); break;
    case Screen::flow_error:
      v.title = title_of(shown_flow_);
      v.body.push_back("Could not go on:");
      v.body.push_back(message_);
      v.legend = "OK: close";
      break;
    case Screen::occlusion: v.title = "Occlusion"; break;
    case Screen::output: v.title = "Output"; break;
    case Screen::status: view_status(v); break;
    case Screen::calibration_data: v.title = "Calibration data"; break;
    case Screen::confirm_reset:
      v.title = "Factory reset?";
      v.body.push_back("Erases every calibration and setting");
      v.body.push_back("It cannot be undone");
      v.legend = "Up/Down: choose  OK: select  Back: cancel";
      break;
    default: view_flow(v); break;
  }
  if (!notice_.empty()) v.hint = notice_;  // how the last action went, over the flow's hint
  return v;
}

void Menu::view_flow(MenuView& v) const {
  v.title = title_of(flow_of(screen_));
  v.legend = "Back: cancel";
  switch (screen_) {
    case Screen::camera_capture:
      v.overlay = Overlay::target;
      v.body.push_back(views_ < options_.min_camera_views
                           ? fmt::format("Views: {} of {} needed", views_, options_.min_camera_views)
                           : fmt::format("Views: {}", views_));
      v.body.push_back(target_seen_ ? "Target: in view" : "Target: not in view");
      v.hint = target_seen_ ? coverage_hint_ : "Show the target to the camera";
      v.legend = v.items.size() > 1 ? "Up/Down: choose  OK: select  Back: cancel" : "OK: capture  Back: cancel";
      break;
    case Screen::camera_solving:
      v.body.push_back(fmt::format("Solving with {} views", views_));
      break;
    case Screen::pointer_countdown: {
      const double total = options_.countdown_s;
      const double elapsed = std::max(0.0, ns_to_s(now_ - countdown_start_));
      v.body.push_back("Put the tip in the divot");
      v.body.push_back(fmt::format("Starting in {:.0f}", std::ceil(std::max(0.0, total - elapsed))));
      v.progress = fraction(elapsed, total);
      v.hint = "Pivot the pointer when the count ends";
      break;
    }
    case Screen::pointer_collecting:
      v.body.push_back("Pivot the pointer about its tip");
      v.body.push_back(wanted_ > 0 ? fmt::format("Poses: {} of {}", distinct_, wanted_) : "Poses: 0");
      v.progress = fraction(distinct_, wanted_);
      v.hint = "Swing the handle wide, tip still";
      break;
    case Screen::pointer_solving:
      v.body.push_back(fmt::format("Solving with {} poses", distinct_));
      break;
    case Screen::registration_loading:
      v.body.push_back("Loading the landmarks");
      break;
    case Screen::registration_touch: {
      const int n = static_cast<int>(landmarks_.size());
      const std::string& name = landmarks_[static_cast<std::size_t>(step_)];
      v.body.push_back(fmt::format("Touch landmark {} of {}: {}", step_ + 1, n, name));
      v.progress = fraction(step_, n);
      v.hint = "Hold the tip on it, then press OK";
      v.overlay = Overlay::landmark;
      v.landmark = step_;
      v.legend = step_ > 0 ? "OK: record  Back: previous" : "OK: record  Back: cancel";
      break;
    }
    case Screen::registration_solving:
      v.body.push_back(fmt::format("Solving with {} landmarks", landmarks_.size()));
      break;
    default: break;
  }
}

void Menu::view_verdict(MenuView& v) const {
  v.title = title_of(shown_flow_);
  if (verdict_ == Verdict::failed) {
    v.body.push_back("Solve failed");
  } else if (shown_flow_ == Flow::camera) {
    v.body.push_back(fmt::format("RMS {:.2f} px: {}", figure_, to_string(verdict_)));
  } else {
    v.body.push_back(fmt::format("{} {:.2f} mm: {}", shown_flow_ == Flow::pointer ? "Error" : "FRE", figure_ * 1e3,
                                 to_string(verdict_)));
  }
  if (!left_out_.empty()) v.body.push_back(left_out_);
  if (!message_.empty()) v.body.push_back(message_);
  if (verdict_ == Verdict::poor) v.body.push_back("Over the quality limit: try again");
  if (shown_flow_ == Flow::registration && verdict_ != Verdict::failed) v.overlay = Overlay::wireframe;
  v.legend = verdict_ == Verdict::good ? "OK: accept  Back: reject" : "OK: try again  Back: reject";
}

void Menu::view_status(MenuView& v) const {
  v.title = "Status";
  v.legend = "Back: return";
  if (!status_) {
    v.body.push_back("Waiting for the figures");
    return;
  }
  v.body.push_back(fmt::format("Tracker {:.0f} Hz, {} dropped", status_->tracker_hz, status_->tracker_drops));
  v.body.push_back(fmt::format("Camera {:.1f} fps", status_->camera_fps));
  v.body.push_back(fmt::format("Render {:.1f} fps", status_->render_fps));
  v.body.push_back(fmt::format("Loop jitter {:.0f} us, max {:.0f} us", status_->loop_jitter_p99_us,
                               status_->loop_jitter_max_us));
  v.body.push_back(age_line("Camera", "calibrated", status_->camera_age_s));
  v.body.push_back(age_line("Pointer", "calibrated", status_->pointer_age_s));
  v.body.push_back(age_line("Object", "registered", status_->registration_age_s));
}

}  // namespace arkiosk::field
