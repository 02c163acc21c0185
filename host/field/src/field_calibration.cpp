#include "arkiosk/field/field.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include "arkiosk/calib/stored.hpp"
#include "arkiosk/core/event_log.hpp"
#include "arkiosk/core/log.hpp"
#include "arkiosk/core/transform_json.hpp"

namespace arkiosk::field {
namespace {

auto log() { return logger("field"); }

constexpr double kDeg = std::numbers::pi / 180.0;
// The documents the field flows own, and the suffix of their last-good copies.
constexpr std::array<std::string_view, 3> kDocuments = {calib::kCameraState, calib::kPointerState,
                                                        calib::kObjectState};
constexpr std::string_view kGoodSuffix = "-good";
constexpr std::array<std::string_view, 3> kKinds = {"camera_calibration", "pointer_calibration",
                                                    "object_registration"};

std::string good_name(std::string_view name) { return std::string(name) + std::string(kGoodSuffix); }

// How far the farthest corner moved between two views of the target (infinite when they
// do not hold the same corners).
double largest_move(const calib::CalibrationView& a, const calib::CalibrationView& b) {
  if (a.points.size() != b.points.size() || a.points.empty()) return INFINITY;
  double largest = 0;
  for (std::size_t i = 0; i < a.points.size(); ++i)
    largest = std::max(largest, (a.points[i].pixel - b.points[i].pixel).norm());
  return largest;
}

}  // namespace

Result<FieldCalibration> FieldCalibration::create(FieldCalibrationSetup setup) {
  if (setup.pivot_poses < static_cast<int>(setup.pivot.min_poses) || setup.pivot_poses > 10000) {
    return fail(Errc::invalid_argument,
                fmt::format("field calibration: pivot_poses {} must be from the pivot's minimum of {} to 10000",
                            setup.pivot_poses, setup.pivot.min_poses));
  }
  if (!(setup.distinct_deg > 0 && setup.distinct_deg < 90)) {
    return fail(Errc::invalid_argument, "field calibration: distinct_deg must be more than 0 and less than 90");
  }
  if (!(setup.touch_window_s > 0 && setup.touch_window_s <= 10)) {
    return fail(Errc::invalid_argument, "field calibration: the touch window must be more than 0 and at most 10 s");
  }
  if (!(setup.same_view_px > 0 && std::isfinite(setup.same_view_px))) {
    return fail(Errc::invalid_argument, "field calibration: same_view_px must be a positive number of pixels");
  }
  if (setup.target.columns < 2 || setup.target.rows < 2 || !(setup.target.square_m > 0)) {
    return fail(Errc::invalid_argument, "field calibration: the target needs at least 2x2 corners and a positive square");
  }
  auto store = StateStore::open(setup.state_dir);
  if (!store) return tl::unexpected(store.error());
  return FieldCalibration(std::move(setup), std::move(*store));
}

std::optional<Transform> FieldCalibration::proposed_object() const {
  if (!registration_result_) return std::nullopt;
  return registration_result_->T_world_model;
}

void FieldCalibration::fill_ages(MenuStatus& status) const {
  const auto now_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                          std::chrono::system_clock::now().time_since_epoch())
                          .count();
  const auto age = [&](std::size_t i) -> std::optional<double> {
    if (!store_.exists(kDocuments[i])) return std::nullopt;
    auto doc = store_.load(kDocuments[i], kKinds[i]);
    if (!doc || doc->saved_unix_ns <= 0) return std::nullopt;
    return std::max(0.0, 1e-9 * static_cast<double>(now_ns - doc->saved_unix_ns));
  };
  status.camera_age_s = age(0);
  status.pointer_age_s = age(1);
  status.registration_age_s = age(2);
}

void FieldCalibration::carry_out(std::span<const MenuCommand> commands, Menu& menu) {
  for (const MenuCommand& command : commands) {
    log()->debug("menu: {}", to_string(command));
    if (const auto* begin = std::get_if<menu::Start>(&command)) {
      start(begin->flow, menu);
    } else if (const auto* stop = std::get_if<menu::Stop>(&command)) {
      if (flow_ == stop->flow) flow_.reset();
      corners_.clear();
      collecting_ = false;
    } else if (std::holds_alternative<menu::CaptureView>(command)) {
      capture_view(menu);
    } else if (std::holds_alternative<menu::StartCollection>(command)) {
      if (flow_ == Flow::pointer) {
        collecting_ = true;
        // The countdown's end. The box ticks the menu on CLOCK_MONOTONIC, the samples'
        // clock; a test may tick it with its own, earlier one.
        collection_start_ns_ = std::min(monotonic_ns(), menu.now());
      }
    } else if (const auto* solving = std::get_if<menu::Solve>(&command)) {
      solve(solving->flow, menu);
    } else if (const auto* touch = std::get_if<menu::RecordLandmark>(&command)) {
      record_landmark(touch->index, menu);
    } else if (const auto* accepted = std::get_if<menu::Accept>(&command)) {
      accept(accepted->flow, menu);
    } else if (const auto* rejected = std::get_if<menu::Reject>(&command)) {
      log()->info("{} calibration rejected: nothing saved", to_string(rejected->flow));
      emit_event("calibration_rejected", {{"flow", to_string(rejected->flow)}});
      if (flow_ == rejected->flow) flow_.reset();
      registration_result_.reset();
    } else if (std::holds_alternative<menu::SaveCalibration>(command)) {
      save_last_good(menu);
    } else if (std::holds_alternative<menu::RestoreLastGood>(command)) {
      restore_last_good(menu);
    } else if (std::holds_alternative<menu::FactoryReset>(command)) {
      factory_reset(menu);
    }
  }
}

void FieldCalibration::start(Flow flow, Menu& menu) {
  flow_ = flow;
  seen_.reset();
  corners_.clear();
  collecting_ = false;
  switch (flow) {
    case Flow::camera:
      views_.clear();
      camera_result_.reset();
      break;
    case Flow::pointer:
      poses_.clear();
      pointer_result_.reset();
      break;
    case Flow::registration: {
      touched_.assign(setup_.landmarks.size(), Vec3::Zero());
      registration_result_.reset();
      recent_.clear();
      auto tip = calib::load_pointer_tip(store_);
      if (!tip) {
        flow_.reset();
        menu.on_flow_failed(flow, "Calibrate the pointer first: " + tip.error().message);
        return;
      }
      tip_ = *tip;
      std::vector<std::string> names;
      for (const ModelLandmark& l : setup_.landmarks) names.push_back(l.name);
      menu.on_registration_started(std::move(names));
      break;
    }
  }
}

std::string FieldCalibration::coverage_hint() const {
  // The image in 3x3 parts; the first one no captured view has reached is the hint.
  std::array<bool, 9> covered{};
  if (!seen_) return {};
  const ImageSize size = seen_->size;
  for (const calib::CalibrationView& v : views_)
    for (const calib::PointPixel& p : v.points) {
      const int col = std::clamp(static_cast<int>(3 * p.pixel.x() / size.width), 0, 2);
      const int row = std::clamp(static_cast<int>(3 * p.pixel.y() / size.height), 0, 2);
      covered[static_cast<std::size_t>(3 * row + col)] = true;
    }
  static constexpr std::array<const char*, 9> kWhere = {"top left", "top", "top right", "left", "centre",
                                                        "right", "bottom left", "bottom", "bottom right"};
  // Corners first: they constrain the distortion most.
  for (int i : {0, 2, 6, 8, 1, 3, 5, 7, 4})
    if (!covered[static_cast<std::size_t>(i)]) return fmt::format("Show the target at the {}", kWhere[static_cast<std::size_t>(i)]);
  return "Tilt the target for more views";
}

void FieldCalibration::on_camera_frame(const VideoFrame& frame, Menu& menu) {
  if (flow_ != Flow::camera || camera_result_) return;
  auto d = calib::detect_target(frame, setup_.target, fmt::format("view {}", views_.size() + 1));
  corners_.clear();
  if (!d) {
    log()->warn("camera flow: {}", d.error().message);
    seen_.reset();
    menu.on_target_seen(false, "");
    return;
  }
  seen_ = d->found ? std::optional(std::move(*d)) : std::nullopt;
  if (seen_)
    for (const calib::PointPixel& p : seen_->view.points) corners_.push_back(p.pixel);
  menu.on_target_seen(seen_.has_value(), seen_ ? coverage_hint() : "Show the target to the camera");
}

void FieldCalibration::capture_view(Menu& menu) {
  if (flow_ != Flow::camera) return;
  if (!seen_) {
    menu.on_notice("No target in view: nothing captured");
    return;
  }
  for (const calib::CalibrationView& kept : views_) {
    if (largest_move(kept, seen_->view) < setup_.same_view_px) {
      menu.on_notice("Nearly a view already kept: move or tilt the target");
      return;
    }
  }
  views_.push_back(seen_->view);
  view_size_ = seen_->size;
  log()->info("camera flow: view {} captured ({} corners)", views_.size(), seen_->view.points.size());
  emit_event("camera_view_captured", {{"views", views_.size()}, {"corners", seen_->view.points.size()}});
  menu.on_view_captured(static_cast<int>(views_.size()));
  menu.on_target_seen(true, coverage_hint());
}

void FieldCalibration::on_pointer(const PointerSample& sample, Menu& menu) {
  if (flow_ == Flow::registration) {
    recent_.push_back(sample);
    const TimeNs keep_from = sample.t_ns - s_to_ns(setup_.touch_window_s);
    std::erase_if(recent_, [&](const PointerSample& s) { return s.t_ns < keep_from; });
    return;
  }
  if (flow_ != Flow::pointer || !collecting_ || pointer_result_ || !sample.valid) return;
  // A sample taken before the countdown ended (still queued behind a slow reader) is the
  // pointer being got ready, not pivoted.
  if (sample.t_ns < collection_start_ns_) return;
  if (static_cast<int>(poses_.size()) >= setup_.pivot_poses) return;
  const Transform pose = sample.T_tracker_rcv.transform();
  const Quat q(pose.linear());
  for (const Transform& kept : poses_) {
    if (angle_between(q, Quat(kept.linear())) < setup_.distinct_deg * kDeg) return;
  }
  poses_.push_back(pose);
  menu.on_pointer_sample(static_cast<int>(poses_.size()), setup_.pivot_poses);
}

void FieldCalibration::record_landmark(int index, Menu& menu) {
  if (flow_ != Flow::registration || index < 0 || index >= static_cast<int>(touched_.size())) return;
  // The touch window up to the newest sample; none when that sample was measured more
  // than kStale ago, rather than a position from before: the tracker has gone quiet, or
  // its reader runs so late that the newest pose may be from before the tip reached the
  // landmark.
  constexpr TimeNs kStale = 500'000'000;
  if (recent_.empty() || monotonic_ns() - recent_.back().t_ns > kStale) {
    menu.on_notice("No pointer fix: hold the tip on the landmark and press OK again");
    return;
  }
  Vec3 sum = Vec3::Zero();
  int n = 0;
  for (const PointerSample& s : recent_) {
    if (!s.valid) continue;
    sum += setup_.T_world_tracker * (s.T_tracker_rcv.transform() * *tip_);
    ++n;
  }
  if (n == 0) {
    menu.on_notice("No pointer fix: hold the tip on the landmark and press OK again");
    return;
  }
  touched_[static_cast<std::size_t>(index)] = sum / n;
  const Vec3& p = touched_[static_cast<std::size_t>(index)];
  log()->info("registration: landmark {} '{}' at ({:.4f}, {:.4f}, {:.4f}) m from {} samples", index + 1,
              setup_.landmarks[static_cast<std::size_t>(index)].name, p.x(), p.y(), p.z(), n);
  emit_event("landmark_touched", {{"index", index}, {"name", setup_.landmarks[static_cast<std::size_t>(index)].name},
                                  {"p_tracker", {p.x(), p.y(), p.z()}}, {"samples", n}});
  menu.on_landmark_touched(index);
}

namespace {
// A solve's outcome for the event stream: its verdict and figures (the document's data
// that Accept would save; null when it failed).
void solved_event(Flow flow, Verdict verdict, const std::string& message, const nlohmann::json& figures) {
  emit_event("calibration_result",
             {{"flow", to_string(flow)}, {"verdict", to_string(verdict)}, {"message", message}, {"figures", figures}});
}
}  // namespace

void FieldCalibration::solve(Flow flow, Menu& menu) {
  if (flow_ != flow) return;
  switch (flow) {
    case Flow::camera: {
      if (views_.empty()) {
        menu.on_camera_solved(0, Verdict::failed, "No views captured");
        solved_event(flow, Verdict::failed, "No views captured", nullptr);
        return;
      }
      auto c = calib::calibrate_planar(views_, view_size_, setup_.camera);
      if (!c) {
        log()->warn("camera solve failed: {}", c.error().message);
        solved_event(flow, Verdict::failed, c.error().message, nullptr);
        menu.on_camera_solved(0, Verdict::failed, c.error().message);
        return;
      }
      log()->info("camera solve: {}", c->message);
      const Verdict v = c->verdict == calib::CalibrationVerdict::ok ? Verdict::good : Verdict::poor;
      menu.on_camera_solved(c->rms_px, v, c->message);
      solved_event(flow, v, c->message, calib::camera_document(*c).data);
      camera_result_ = std::move(*c);
      return;
    }
    case Flow::pointer: {
      collecting_ = false;
      auto p = calib::calibrate_pivot(poses_, setup_.pivot);
      if (!p) {
        log()->warn("pointer solve failed: {}", p.error().message);
        solved_event(flow, Verdict::failed, p.error().message, nullptr);
        menu.on_pointer_solved(0, Verdict::failed, p.error().message);
        return;
      }
      log()->info("pointer solve: {}", p->message);
      const Verdict v = p->verdict == calib::PivotVerdict::ok ? Verdict::good : Verdict::poor;
      const LeftOut left_out = setup_.pivot.robust ? LeftOut{p->outliers.size(), p->total, {}} : LeftOut{};
      menu.on_pointer_solved(p->rms_m, v, p->message, left_out);
      solved_event(flow, v, p->message, calib::pointer_document(*p).data);
      pointer_result_ = std::move(*p);
      return;
    }
    case Flow::registration: {
      std::vector<Vec3> model;
      for (const ModelLandmark& l : setup_.landmarks) model.push_back(l.p_model);
      auto r = calib::register_points(model, touched_, {}, setup_.registration);
      if (!r) {
        log()->warn("registration failed: {}", r.error().message);
        solved_event(flow, Verdict::failed, r.error().message, nullptr);
        menu.on_registration_solved(0, Verdict::failed, r.error().message);
        return;
      }
      log()->info("registration of {}: {}", setup_.object, r->message);
      const Verdict v = r->verdict == calib::RegistrationVerdict::ok ? Verdict::good : Verdict::poor;
      // Shown whenever the set was big enough to be judged (at least 6 landmarks).
      const LeftOut left_out = r->max_left_out > 0 ? LeftOut{r->outliers.size(), touched_.size(), r->outliers} : LeftOut{};
      menu.on_registration_solved(r->fre_m, v, r->message, left_out);
      solved_event(flow, v, r->message,
                   {{"fre_m", r->fre_m}, {"landmarks", touched_.size()}, {"left_out", r->outliers},
                    {"object", setup_.object}, {"pose_in_world", transform_json(r->T_world_model)}});
      registration_result_ = std::move(*r);
      return;
    }
  }
}

void FieldCalibration::accept(Flow flow, Menu& menu) {
  std::optional<StateDocument> doc;
  std::string_view name;
  if (flow == Flow::camera && camera_result_) {
    doc = calib::camera_document(*camera_result_);
    name = calib::kCameraState;
  } else if (flow == Flow::pointer && pointer_result_) {
    doc = calib::pointer_document(*pointer_result_);
    name = calib::kPointerState;
  } else if (flow == Flow::registration && registration_result_) {
    doc = calib::transform_document("object_registration", registration_result_->T_world_model,
                                    {{"fre_m", registration_result_->fre_m},
                                     {"object", setup_.object},
                                     {"landmarks", setup_.landmarks.size()}});
    name = calib::kObjectState;
  }
  if (flow_ == flow) flow_.reset();
  if (!doc) {
    menu.on_notice("Nothing to save");
    return;
  }
  if (auto ok = store_.save(name, *doc); !ok) {
    log()->error("saving the {} calibration failed; the previous one is kept: {}", to_string(flow), ok.error().message);
    menu.on_notice(fmt::format("Save failed: {}", ok.error().message));
    return;
  }
  log()->info("{} calibration saved to {}", to_string(flow), store_.path_of(name).string());
  emit_event("calibration_accepted", {{"flow", to_string(flow)}, {"path", store_.path_of(name).string()}});
  menu.on_notice(fmt::format("Saved: {} calibration", to_string(flow)));
}

void FieldCalibration::save_last_good(Menu& menu) {
  // Every current document is read first, so an unreadable one leaves the last-good set
  // as it was rather than half replaced.
  std::vector<std::pair<std::string, StateDocument>> set;
  for (std::size_t i = 0; i < kDocuments.size(); ++i) {
    if (!store_.exists(kDocuments[i])) continue;
    auto doc = store_.load(kDocuments[i], kKinds[i]);
    if (!doc) {
      menu.on_notice(fmt::format("Save failed, nothing changed: {}", doc.error().message));
      return;
    }
    set.emplace_back(good_name(kDocuments[i]), std::move(*doc));
  }
  for (std::size_t k = 0; k < set.size(); ++k) {
    if (auto ok = store_.save(set[k].first, set[k].second); !ok) {
      menu.on_notice(fmt::format("Save failed after {} of {}: {}", k, set.size(), ok.error().message));
      return;
    }
  }
  log()->info("{} calibration document(s) kept as the last good set", set.size());
  menu.on_notice(set.empty() ? "No calibration to save yet"
                             : fmt::format("Saved as last good: {} calibration(s)", set.size()));
}

void FieldCalibration::restore_last_good(Menu& menu) {
  int restored = 0;
  for (std::size_t i = 0; i < kDocuments.size(); ++i) {
    if (!store_.exists(good_name(kDocuments[i]))) continue;
    auto doc = store_.load(good_name(kDocuments[i]), kKinds[i]);
    if (!doc) {
      menu.on_notice(fmt::format("Restore failed: {}", doc.error().message));
      return;
    }
    if (auto ok = store_.save(kDocuments[i], *doc); !ok) {
      menu.on_notice(fmt::format("Restore failed: {}", ok.error().message));
      return;
    }
    ++restored;
  }
  log()->info("{} calibration document(s) restored from the last good set", restored);
  menu.on_notice(restored ? fmt::format("Restored {} calibration(s)", restored)
                          : "Restore failed: no last good calibration saved");
}

void FieldCalibration::factory_reset(Menu& menu) {
  namespace fs = std::filesystem;
  const auto stamp = std::chrono::duration_cast<std::chrono::seconds>(
                         std::chrono::system_clock::now().time_since_epoch())
                         .count();
  // A folder of its own, even for two resets in one second: a rename must never replace
  // what an earlier reset moved aside.
  std::error_code ec;
  fs::path aside = store_.directory() / fmt::format("factory-reset-{}", stamp);
  for (int n = 2; fs::exists(aside, ec); ++n) aside = store_.directory() / fmt::format("factory-reset-{}-{}", stamp, n);
  int moved = 0;
  for (std::string_view name : kDocuments) {
    for (const std::string& n : {std::string(name), good_name(name)}) {
      // The document and the last good version the store kept of it, which a later
      // recovery must not bring back.
      for (const fs::path& file : {store_.path_of(n), store_.previous_path_of(n)}) {
        if (!fs::is_regular_file(file, ec)) continue;
        fs::create_directories(aside, ec);
        if (!ec) fs::rename(file, aside / file.filename(), ec);
        if (ec) {
          menu.on_notice(fmt::format("Reset failed: {}: {}", file.string(), ec.message()));
          return;
        }
        if (file == store_.path_of(n)) ++moved;
      }
    }
  }
  log()->warn("factory reset: {} calibration document(s) moved to {}", moved, aside.string());
  menu.on_notice(moved ? "Factory reset: calibration cleared" : "Factory reset: there was no calibration");
}

}  // namespace arkiosk::field
