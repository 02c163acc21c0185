#include "arkiosk/app/menu.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include <fmt/format.h>

namespace arkiosk::app {
namespace {

// The calibration data screen's items.
namespace data_item {
constexpr int save = 0, restore = 1, reset = 2;
}

constexpr const char* kChoose = "Up/Down: choose  OK: select  Back: return";

TopItem top_item_of(Flow flow) {
  switch (flow) {
    case Flow::camera: return TopItem::camera;
    case Flow::pointer: return TopItem::pointer;
    case Flow::registration: return TopItem::registration;
  }
  return TopItem::camera;
}

// A flow's screens are titled as its top item.
std::string_view title_of(Flow flow) { return label_of(top_item_of(flow)); }

// For notices: "Camera rejected: nothing changed".
std::string_view name_of(Flow flow) {
  switch (flow) {
    case Flow::camera: return "Camera";
    case Flow::pointer: return "Pointer";
    case Flow::registration: return "Registration";
  }
  return "";
}

std::string_view saving_text(Flow flow) {
  switch (flow) {
    case Flow::camera: return "Saving the camera calibration";
    case Flow::pointer: return "Saving the pointer calibration";
    case Flow::registration: return "Saving the registration";
  }
  return "";
}



// The item shown at `place` of a mode's screen (in its table's order).
template <NamedEnum E>
E chosen(int place) {
  return enum_values<E>().at(static_cast<std::size_t>(place));
}

// A mode's screen: its labels, in its table's order.
template <NamedEnum E>
std::vector<std::string> labels() {
  std::vector<std::string> out;
  for (E value : enum_values<E>()) out.emplace_back(label_of(value));
  return out;
}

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

std::string_view to_string(Flow flow) {
  switch (flow) {
    case Flow::camera: return "camera";
    case Flow::pointer: return "pointer";
    case Flow::registration: return "registration";
  }
  return "?";
}

std::string_view to_string(Verdict verdict) {
  switch (verdict) {
    case Verdict::good: return "good";
    case Verdict::poor: return "poor";
    case Verdict::failed: return "failed";
  }
  return "?";
}

std::string to_string(const MenuCommand& command) {
  struct Describe {
    std::string operator()(const menu::Start& c) const { return fmt::format("start {}", to_string(c.flow)); }
    std::string operator()(const menu::Stop& c) const { return fmt::format("stop {}", to_string(c.flow)); }
    std::string operator()(const menu::CaptureView&) const { return "capture view"; }
    std::string operator()(const menu::Solve& c) const { return fmt::format("solve {}", to_string(c.flow)); }
    std::string operator()(const menu::StartCollection&) const { return "start collection"; }
    std::string operator()(const menu::RecordLandmark& c) const { return fmt::format("record landmark {}", c.index); }
    std::string operator()(const menu::Accept& c) const { return fmt::format("accept {}", to_string(c.flow)); }
    std::string operator()(const menu::Reject& c) const { return fmt::format("reject {}", to_string(c.flow)); }
    std::string operator()(const menu::DropObjects&) const { return "drop objects"; }
    std::string operator()(const menu::SetOcclusion& c) const {
      return fmt::format("set occlusion {}", arkiosk::name_of(c.mode));
    }
    std::string operator()(const menu::SetOutput& c) const { return fmt::format("set output {}", arkiosk::name_of(c.mode)); }
    std::string operator()(const menu::SaveCalibration&) const { return "save calibration"; }
    std::string operator()(const menu::RestoreLastGood&) const { return "restore last good"; }
    std::string operator()(const menu::FactoryReset&) const { return "factory reset"; }
    std::string operator()(const menu::ExitMenu&) const { return "exit menu"; }
  };
  return std::visit(Describe{}, command);
}

std::string_view to_string(Screen screen) {
  switch (screen) {
    case Screen::closed: return "closed";
    case Screen::top: return "top";
    case Screen::camera_capture: return "camera_capture";
    case Screen::camera_solving: return "camera_solving";
    case Screen::pointer_countdown: return "pointer_countdown";
    case Screen::pointer_collecting: return "pointer_collecting";
    case Screen::pointer_solving: return "pointer_solving";
    case Screen::registration_loading: return "registration_loading";
    case Screen::registration_touch: return "registration_touch";
    case Screen::registration_solving: return "registration_solving";
    case Screen::verdict: return "verdict";
    case Screen::flow_error: return "flow_error";
    case Screen::occlusion: return "occlusion";
    case Screen::output: return "output";
    case Screen::status: return "status";
    case Screen::calibration_data: return "calibration_data";
    case Screen::confirm_reset: return "confirm_reset";
  }
  return "?";
}

Result<Menu> Menu::create(const MenuOptions& options) {
  if (options.min_camera_views < 1)
    return fail(Errc::invalid_argument, fmt::format("menu: min_camera_views is {}; it must be 1 or more",
                                                    options.min_camera_views));
  if (!(std::isfinite(options.countdown_s) && options.countdown_s >= 0 && options.countdown_s <= 60))
    return fail(Errc::invalid_argument,
                fmt::format("menu: countdown_s is {}; it must be from 0 to 60 seconds", options.countdown_s));
  return Menu(options);
}

Menu::Menu(const MenuOptions& options)
    : options_(options), occlusion_(options.occlusion), output_(options.output) {}

std::vector<std::string> Menu::items() const {
  switch (screen_) {
    case Screen::top: {
      std::vector<std::string> out;
      for (const TopItem item : enum_values<TopItem>()) {
        if (item == TopItem::occlusion) out.push_back(fmt::format("{}: {}", label_of(item), label_of(occlusion_)));
        else if (item == TopItem::output) out.push_back(fmt::format("{}: {}", label_of(item), label_of(output_)));
        else out.emplace_back(label_of(item));
      }
      return out;
    }
    case Screen::camera_capture:
      if (views_ >= options_.min_camera_views) return {"Capture view", fmt::format("Solve ({} views)", views_)};
      return {"Capture view"};
    case Screen::occlusion: return labels<render::Occlusion>();
    case Screen::output: return labels<render::OutputMode>();
    case Screen::calibration_data: return {"Save now", "Restore last good", "Factory reset"};
    case Screen::confirm_reset: return {"No", "Yes"};
    default: return {};
  }
}

void Menu::on_button(const gpio::ButtonEvent& e) {
  using gpio::Action;
  using gpio::Button;
  now_ = std::max(now_, e.t_ns);
  // A verdict takes a decision the technician must have seen: an OK or Back pressed
  // before it appeared (queued behind a quick solve, a double press on "Solve") or
  // within a quarter second of it does not accept or reject it.
  constexpr TimeNs kVerdictGuardNs = 250'000'000;
  if (screen_ == Screen::verdict && e.action == Action::press && (e.button == Button::ok || e.button == Button::back) &&
      e.t_ns < verdict_shown_at_ + kVerdictGuardNs) {
    return;
  }
  if (e.action == Action::release || screen_ == Screen::closed) {
    // Closed, only OK's press opens it: a bump of another button shows nothing.
    if (screen_ == Screen::closed && e.button == Button::ok && e.action == Action::press) {
      notice_.clear();
      screen_ = Screen::top;
      selected_ = top_selected_ = 0;
    }
    return;
  }
  // The long press comes after its own press (the debouncer's order), which already went
  // up one level; from there it goes the rest of the way. The press's notice stays.
  if (e.action == Action::long_press) {
    if (e.button == Button::back) to_top();
    return;
  }
  const bool up_down = e.button == Button::up || e.button == Button::down;
  if (e.action == Action::repeat && !up_down) return;  // no repeated captures or cancels
  notice_.clear();
  switch (e.button) {
    case Button::up: move(-1); break;
    case Button::down: move(+1); break;
    case Button::ok: press_ok(e.t_ns); break;
    case Button::back: press_back(); break;
  }
}

void Menu::move(int step) {
  const int n = static_cast<int>(items().size());
  if (n == 0) return;
  selected_ = ((std::clamp(selected_, 0, n - 1) + step) % n + n) % n;
}

void Menu::press_ok(TimeNs t_ns) {
  const int n = static_cast<int>(items().size());
  const int sel = n > 0 ? std::clamp(selected_, 0, n - 1) : 0;
  switch (screen_) {
    case Screen::top:
      top_selected_ = sel;
      switch (chosen<TopItem>(sel)) {
        case TopItem::camera: start(Flow::camera, t_ns); break;
        case TopItem::pointer: start(Flow::pointer, t_ns); break;
        case TopItem::registration: start(Flow::registration, t_ns); break;
        case TopItem::drop:
          emit(menu::DropObjects{});
          notice_ = "Dropping the objects";
          break;
        case TopItem::occlusion:
          screen_ = Screen::occlusion;
          selected_ = place_of(occlusion_);
          break;
        case TopItem::output:
          screen_ = Screen::output;
          selected_ = place_of(output_);
          break;
        case TopItem::status: screen_ = Screen::status; break;
        case TopItem::data:
          screen_ = Screen::calibration_data;
          selected_ = 0;
          break;
        case TopItem::close:
          emit(menu::ExitMenu{});
          screen_ = Screen::closed;
          break;
      }
      break;
    case Screen::occlusion:
      occlusion_ = chosen<render::Occlusion>(sel);
      emit(menu::SetOcclusion{occlusion_});
      notice_ = fmt::format("Occlusion: {}", label_of(occlusion_));
      to_top();
      break;
    case Screen::output:
      output_ = chosen<render::OutputMode>(sel);
      emit(menu::SetOutput{output_});
      notice_ = fmt::format("Output: {}", label_of(output_));
      to_top();
      break;
    case Screen::calibration_data:
      if (sel == data_item::save) {
        emit(menu::SaveCalibration{});
        notice_ = "Saving the calibration";
      } else if (sel == data_item::restore) {
        emit(menu::RestoreLastGood{});
        notice_ = "Restoring the last good calibration";
      } else {
        screen_ = Screen::confirm_reset;
        selected_ = 0;  // "No": a reset is never one press away
      }
      break;
    case Screen::confirm_reset:
      if (sel == 1) {
        emit(menu::FactoryReset{});
        notice_ = "Resetting to the factory state";
        to_top();
      } else {
        screen_ = Screen::calibration_data;
        selected_ = data_item::reset;
        notice_ = "Nothing was reset";
      }
      break;
    case Screen::camera_capture:
      if (sel == 1) {
        emit(menu::Solve{Flow::camera});
        screen_ = Screen::camera_solving;
      } else if (target_seen_) {
        emit(menu::CaptureView{});
      } else {
        notice_ = "No target in view: nothing captured";
      }
      break;
    case Screen::registration_touch: emit(menu::RecordLandmark{step_}); break;
    case Screen::verdict:
      if (verdict_ == Verdict::good) {
        end_flow(menu::Accept{shown_flow_}, std::string(saving_text(shown_flow_)));
      } else {  // over the gate or unsolved: never saved; try the flow again from its start
        const Flow again = shown_flow_;
        end_flow(menu::Reject{again}, "");
        start(again, t_ns);
      }
      break;
    case Screen::flow_error: to_top(); break;
    default: break;  // solving, countdown, collecting, loading, status: OK does nothing
  }
}

void Menu::press_back() {
  switch (screen_) {
    case Screen::top:
      emit(menu::ExitMenu{});
      screen_ = Screen::closed;
      break;
    case Screen::confirm_reset:
      screen_ = Screen::calibration_data;
      selected_ = data_item::reset;
      break;
    case Screen::registration_touch:
      if (step_ > 0) {
        --step_;  // the app overwrites that landmark when it is recorded again
        break;
      }
      to_top();
      break;
    default: to_top(); break;  // submenus go up; a flow is cancelled (or its result rejected)
  }
}

void Menu::to_top() {
  if (screen_ == Screen::closed || screen_ == Screen::top) return;
  cancel_flow();
  screen_ = Screen::top;
  selected_ = top_selected_;
}

void Menu::cancel_flow() {
  if (!flow_) return;
  const Flow f = *flow_;
  if (screen_ == Screen::verdict) {
    end_flow(menu::Reject{f}, fmt::format("{} rejected: nothing changed", name_of(f)));
  } else {
    end_flow(menu::Stop{f}, fmt::format("{} cancelled: nothing changed", name_of(f)));
  }
}

void Menu::end_flow(MenuCommand command, std::string notice) {
  emit(command);
  top_selected_ = place_of(top_item_of(*flow_));
  flow_.reset();
  notice_ = std::move(notice);
  screen_ = Screen::top;
  selected_ = top_selected_;
}

void Menu::start(Flow flow, TimeNs t_ns) {
  flow_ = flow;
  shown_flow_ = flow;
  top_selected_ = place_of(top_item_of(flow));
  emit(menu::Start{flow});
  selected_ = 0;
  switch (flow) {
    case Flow::camera:
      target_seen_ = false;
      coverage_hint_.clear();
      views_ = 0;
      screen_ = Screen::camera_capture;
      break;
    case Flow::pointer:
      countdown_start_ = now_ = t_ns;
      distinct_ = wanted_ = 0;
      screen_ = Screen::pointer_countdown;
      on_tick(t_ns);  // a countdown of 0 ends at once
      break;
    case Flow::registration:
      landmarks_.clear();
      step_ = 0;
      screen_ = Screen::registration_loading;
      break;
  }
}

void Menu::show_verdict(Flow flow, double figure, Verdict verdict, std::string message) {
  shown_flow_ = flow;
  figure_ = figure;
  verdict_ = verdict;
  message_ = std::move(message);
  screen_ = Screen::verdict;
  selected_ = 0;
  verdict_shown_at_ = now_;  // the newest time seen (buttons, ticks): when it appears
}

void Menu::on_tick(TimeNs now) {
  now_ = std::max(now_, now);
  if (screen_ != Screen::pointer_countdown) return;
  if (now_ - countdown_start_ >= s_to_ns(options_.countdown_s)) {
    emit(menu::StartCollection{});
    screen_ = Screen::pointer_collecting;
  }
}

void Menu::on_target_seen(bool seen, std::string hint) {
  if (flow_ != Flow::camera) return;
  if (seen != target_seen_) notice_.clear();  // "no target" and the like are stale now
  target_seen_ = seen;
  coverage_hint_ = std::move(hint);
}

void Menu::on_view_captured(int views) {
  if (screen_ != Screen::camera_capture) return;
  views_ = std::max(views, 0);
  notice_ = fmt::format("View {} captured", views_);
}

void Menu::on_camera_solved(double rms_px, Verdict verdict, std::string message) {
  if (screen_ == Screen::camera_solving) show_verdict(Flow::camera, rms_px, verdict, std::move(message));
}

void Menu::on_pointer_sample(int distinct, int wanted) {
  if (screen_ != Screen::pointer_collecting || wanted < 1) return;
  distinct_ = std::clamp(distinct, 0, wanted);
  wanted_ = wanted;
  if (distinct_ >= wanted_) {  // enough poses: solve without waiting for a button
    emit(menu::Solve{Flow::pointer});
    screen_ = Screen::pointer_solving;
  }
}

void Menu::on_pointer_solved(double rms_m, Verdict verdict, std::string message) {
  if (screen_ == Screen::pointer_solving) show_verdict(Flow::pointer, rms_m, verdict, std::move(message));
}

void Menu::on_registration_started(std::vector<std::string> landmarks) {
  if (screen_ != Screen::registration_loading) return;
  if (landmarks.empty()) {
    emit(menu::Stop{Flow::registration});
    flow_.reset();
    shown_flow_ = Flow::registration;
    message_ = "This object has no landmarks to touch";
    screen_ = Screen::flow_error;
    return;
  }
  landmarks_ = std::move(landmarks);
  step_ = 0;
  screen_ = Screen::registration_touch;
}

void Menu::on_landmark_touched(int index) {
  if (screen_ != Screen::registration_touch || index != step_) return;  // a stale or repeated answer
  notice_ = fmt::format("Landmark {} recorded", index + 1);
  if (++step_ == static_cast<int>(landmarks_.size())) {
    emit(menu::Solve{Flow::registration});
    screen_ = Screen::registration_solving;
  }
}

void Menu::on_registration_solved(double fre_m, Verdict verdict, std::string message) {
  if (screen_ == Screen::registration_solving) show_verdict(Flow::registration, fre_m, verdict, std::move(message));
}

void Menu::on_flow_failed(Flow flow, std::string message) {
  if (flow_ != flow) return;
  flow_.reset();
  shown_flow_ = flow;
  message_ = std::move(message);
  screen_ = Screen::flow_error;
  selected_ = 0;
}

void Menu::on_status(const MenuStatus& status) { status_ = status; }

void Menu::on_notice(std::string text) { notice_ = std::move(text); }

std::vector<MenuCommand> Menu::take_commands() { return std::exchange(commands_, {}); }

MenuView Menu::view() const {
  MenuView v;
  v.screen = screen_;
  if (screen_ == Screen::closed) return v;
  v.items = items();
  if (!v.items.empty()) v.selected = std::clamp(selected_, 0, static_cast<int>(v.items.size()) - 1);
  v.legend = kChoose;
  const auto fraction = [](double done, double of) { return of > 0 ? std::clamp(done / of, 0.0, 1.0) : 0.0; };
  switch (screen_) {
    case Screen::closed: break;
    case Screen::top:
      v.title = "Menu";
      v.legend = "Up/Down: choose  OK: select  Back: close";
      break;
    case Screen::camera_capture:
      v.title = title_of(Flow::camera);
      v.overlay = Overlay::target;
      v.body.push_back(views_ < options_.min_camera_views
                           ? fmt::format("Views: {} of {} needed", views_, options_.min_camera_views)
                           : fmt::format("Views: {}", views_));
      v.body.push_back(target_seen_ ? "Target: in view" : "Target: not in view");
      v.hint = target_seen_ ? coverage_hint_ : "Show the target to the camera";
      v.legend = v.items.size() > 1 ? "Up/Down: choose  OK: select  Back: cancel" : "OK: capture  Back: cancel";
      break;
    case Screen::camera_solving:
      v.title = title_of(Flow::camera);
      v.body.push_back(fmt::format("Solving with {} views", views_));
      v.legend = "Back: cancel";
      break;
    case Screen::pointer_countdown: {
      v.title = title_of(Flow::pointer);
      const double total = options_.countdown_s;
      const double elapsed = std::max(0.0, ns_to_s(now_ - countdown_start_));
      v.body.push_back("Put the tip in the divot");
      v.body.push_back(fmt::format("Starting in {:.0f}", std::ceil(std::max(0.0, total - elapsed))));
      v.progress = fraction(elapsed, total);
      v.hint = "Pivot the pointer when the count ends";
      v.legend = "Back: cancel";
      break;
    }
    case Screen::pointer_collecting:
      v.title = title_of(Flow::pointer);
      v.body.push_back("Pivot the pointer about its tip");
      v.body.push_back(wanted_ > 0 ? fmt::format("Poses: {} of {}", distinct_, wanted_) : "Poses: 0");
      v.progress = fraction(distinct_, wanted_);
      v.hint = "Swing the handle wide, tip still";
      v.legend = "Back: cancel";
      break;
    case Screen::pointer_solving:
      v.title = title_of(Flow::pointer);
      v.body.push_back(fmt::format("Solving with {} poses", distinct_));
      v.legend = "Back: cancel";
      break;
    case Screen::registration_loading:
      v.title = title_of(Flow::registration);
      v.body.push_back("Loading the landmarks");
      v.legend = "Back: cancel";
      break;
    case Screen::registration_touch: {
      v.title = title_of(Flow::registration);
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
      v.title = title_of(Flow::registration);
      v.body.push_back(fmt::format("Solving with {} landmarks", landmarks_.size()));
      v.legend = "Back: cancel";
      break;
    case Screen::verdict: {
      v.title = title_of(shown_flow_);
      if (verdict_ == Verdict::failed) {
        v.body.push_back("Solve failed");
      } else if (shown_flow_ == Flow::camera) {
        v.body.push_back(fmt::format("RMS {:.2f} px: {}", figure_, to_string(verdict_)));
      } else {
        v.body.push_back(fmt::format("{} {:.2f} mm: {}", shown_flow_ == Flow::pointer ? "Error" : "FRE", figure_ * 1e3,
                                     to_string(verdict_)));
      }
      if (!message_.empty()) v.body.push_back(message_);
      if (verdict_ == Verdict::poor) v.body.push_back("Over the quality limit: try again");
      if (shown_flow_ == Flow::registration && verdict_ != Verdict::failed) v.overlay = Overlay::wireframe;
      v.legend = verdict_ == Verdict::good ? "OK: accept  Back: reject" : "OK: try again  Back: reject";
      break;
    }
    case Screen::flow_error:
      v.title = title_of(shown_flow_);
      v.body.push_back("Could not go on:");
      v.body.push_back(message_);
      v.legend = "OK: close";
      break;
    case Screen::occlusion: v.title = "Occlusion"; break;
    case Screen::output: v.title = "Output"; break;
    case Screen::status:
      v.title = "Status";
      v.legend = "Back: return";
      if (!status_) {
        v.body.push_back("Waiting for the figures");
        break;
      }
      v.body.push_back(fmt::format("Tracker {:.0f} Hz, {} dropped", status_->tracker_hz, status_->tracker_drops));
      v.body.push_back(fmt::format("Camera {:.1f} fps", status_->camera_fps));
      v.body.push_back(fmt::format("Render {:.1f} fps", status_->render_fps));
      v.body.push_back(fmt::format("Loop jitter {:.0f} us, max {:.0f} us", status_->loop_jitter_p99_us,
                                   status_->loop_jitter_max_us));
      v.body.push_back(age_line("Camera", "calibrated", status_->camera_age_s));
      v.body.push_back(age_line("Pointer", "calibrated", status_->pointer_age_s));
      v.body.push_back(age_line("Object", "registered", status_->registration_age_s));
      break;
    case Screen::calibration_data: v.title = "Calibration data"; break;
    case Screen::confirm_reset:
      v.title = "Factory reset?";
      v.body.push_back("Erases every calibration and setting");
      v.body.push_back("It cannot be undone");
      v.legend = "Up/Down: choose  OK: select  Back: cancel";
      break;
  }
  if (!notice_.empty()) v.hint = notice_;  // how the last action went, over the flow's hint
  return v;
}

}  // namespace arkiosk::app
