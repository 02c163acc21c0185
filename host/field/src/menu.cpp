#include "arkiosk/field/field.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include <fmt/format.h>
#include <fmt/ranges.h>

namespace arkiosk::field {
namespace {

// The calibration data screen's items.
namespace data_item {
constexpr int save = 0, restore = 1, reset = 2;
}

}  // namespace

TopItem top_item_of(Flow flow) {
  switch (flow) {
    case Flow::camera: return TopItem::camera;
    case Flow::pointer: return TopItem::pointer;
    case Flow::registration: return TopItem::registration;
  }
  return TopItem::camera;
}

namespace {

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
      choose_top(chosen<TopItem>(sel), t_ns);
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
    case Screen::calibration_data: choose_data(sel); break;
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

void Menu::choose_top(TopItem item, TimeNs t_ns) {
  switch (item) {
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
}

void Menu::choose_data(int item) {
  if (item == data_item::save) {
    emit(menu::SaveCalibration{});
    notice_ = "Saving the calibration";
  } else if (item == data_item::restore) {
    emit(menu::RestoreLastGood{});
    notice_ = "Restoring the last good calibration";
  } else {
    screen_ = Screen::confirm_reset;
    selected_ = 0;  // "No": a reset is never one press away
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
  left_out_.clear();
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

void Menu::on_pointer_solved(double rms_m, Verdict verdict, std::string message, LeftOut left_out) {
  if (screen_ != Screen::pointer_solving) return;
  show_verdict(Flow::pointer, rms_m, verdict, std::move(message));
  if (left_out.of > 0) left_out_ = fmt::format("Left out: {} of {} poses", left_out.count, left_out.of);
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

void Menu::on_registration_solved(double fre_m, Verdict verdict, std::string message, LeftOut left_out) {
  if (screen_ != Screen::registration_solving) return;
  show_verdict(Flow::registration, fre_m, verdict, std::move(message));
  if (left_out.of == 0) return;
  std::vector<std::string> names;
  for (std::size_t i : left_out.which)
    names.push_back(i < landmarks_.size() ? landmarks_[i] : fmt::format("landmark {}", i + 1));
  left_out_ = fmt::format("Left out: {} of {} landmarks", left_out.count, left_out.of);
  if (!names.empty()) left_out_ += fmt::format(" ({})", fmt::join(names, ", "));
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

}  // namespace arkiosk::field
