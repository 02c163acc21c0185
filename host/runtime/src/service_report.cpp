// The appliance's reporting: the menu's status screen once a second, a status line in the
// log and the event stream every appliance.status_interval_s, and systemd's notify
// protocol (READY, STATUS, the watchdog, STOPPING).
#include "appliance.hpp"

#include <fmt/format.h>

#include "arkiosk/core/event_log.hpp"
#include "arkiosk/core/log.hpp"
#include "arkiosk/core/test_hooks.hpp"

namespace arkiosk::runtime {
namespace {

auto log() { return logger("run"); }

double per_second(std::uint64_t count, double dt) { return static_cast<double>(count) / dt; }

}  // namespace

// A broken notify socket must not keep the kiosk dark: without it systemd may time the
// start out, but outside systemd (or with a stale NOTIFY_SOCKET) the screen still runs.
void Appliance::start_service() {
  if (auto notifier = ServiceNotifier::from_environment(); notifier) {
    service_.notifier = std::move(*notifier);
  } else {
    log()->warn("service notification off: {}", notifier.error().message);
  }
}

void Appliance::service_ready() {
  if (const auto interval = service_.notifier.watchdog_interval()) {
    service_.watchdog.emplace(*interval);
    const double every_s = 0.5e-9 * static_cast<double>(*interval);
    log()->info("watchdog: fed every {:.1f} s while the render and real-time loops run", every_s);
    emit_event("watchdog_on", {{"feed_every_s", every_s}});
  }
  if (auto sent = service_.notifier.send("READY=1\nSTATUS=running"); !sent)
    log()->warn("service notification: {}", sent.error().message);
}

void Appliance::update_status(TimeNs now) {
  if (now - service_.last_menu_status_ns < 1'000'000'000) return;
  const double dt = 1e-9 * static_cast<double>(now - service_.last_menu_status_ns);
  const auto st = dev_.tracker->stats();
  field::MenuStatus status;
  status.tracker_hz = per_second(st.reports - service_.reports_at_status, dt);
  status.tracker_drops = st.lost;
  status.camera_fps = per_second(dev_.camera_frames - service_.camera_frames_at_status, dt);
  status.render_fps = per_second(frames_ - service_.frames_at_status, dt);
  if (world_.interaction) {
    const auto j = world_.interaction->loop->stats().jitter;
    status.loop_jitter_p99_us = j.p99_us;
    status.loop_jitter_max_us = j.max_us;
  }
  field_->fill_ages(status);
  menu_->on_status(status);
  service_.reports_at_status = st.reports;
  service_.camera_frames_at_status = dev_.camera_frames;
  service_.frames_at_status = frames_;
  service_.last_menu_status_ns = now;
}

// Once a frame: WATCHDOG=1 at half systemd's interval while the real-time loop ticks.
// A render loop that hangs never gets here, so either loop hanging starves the watchdog
// and systemd restarts the service (Restart=on-failure).
void Appliance::feed_watchdog(TimeNs now) {
  const auto& interaction = world_.interaction;
  if (kTestHooks && request_.stall_realtime_at_s > 0 && !service_.stalled_for_test && interaction &&
      now - start_ns_ > s_to_ns(request_.stall_realtime_at_s)) {
    log()->warn("test: the real-time loop is made to hang now (--test-stall-realtime-at)");
    interaction->loop->stall_for_test();
    service_.stalled_for_test = true;
  }
  if (!service_.watchdog) return;
  const std::optional<std::uint64_t> ticks =
      interaction ? std::optional<std::uint64_t>(interaction->loop->ticks()) : std::nullopt;
  switch (service_.watchdog->check(now, ticks)) {
    case LoopWatchdog::Decision::not_due: return;
    case LoopWatchdog::Decision::feed:
      if (auto sent = service_.notifier.send("WATCHDOG=1"); !sent) log()->warn("watchdog: {}", sent.error().message);
      return;
    case LoopWatchdog::Decision::withhold:
      log()->error("watchdog: not fed: the real-time loop has not ticked since the last check ({} ticks)", *ticks);
      emit_event("watchdog_withheld", {{"loop_ticks", *ticks}});
      (void)service_.notifier.send("STATUS=watchdog not fed: the real-time loop has stopped ticking");
      return;
  }
}

void Appliance::log_status(TimeNs now) {
  if (now - service_.last_log_ns < s_to_ns(s_.appliance_status_interval_s)) return;
  const double dt = 1e-9 * static_cast<double>(now - service_.last_log_ns);
  const double fps = per_second(frames_ - service_.frames_at_log, dt);
  const auto st = dev_.tracker->stats();
  std::string missing;
  nlohmann::json missing_devices = nlohmann::json::array();
  for (const DeviceWatch* w : {&dev_.camera_watch, &dev_.tracker_watch, &dev_.buttons_watch}) {
    if (w->present()) continue;
    missing += (missing.empty() ? "" : ", ") + w->name();
    missing_devices.push_back(w->name());
  }
  if (missing.empty()) missing = "nothing";
  std::string loop = "off";
  const auto& interaction = world_.interaction;
  if (interaction) {
    const control::LoopStats ls = interaction->loop->stats();
    loop = fmt::format("{} ticks, jitter p99 {:.0f} us, max {:.0f} us", ls.ticks, ls.jitter.p99_us, ls.jitter.max_us);
  }
  const std::string camera = dev_.camera ? (dev_.camera_stalled ? "stalled" : dev_.camera->status().state) : "missing";
  log()->info("status: render {:.1f} fps; camera {}; tracker {} ({} reports, {} lost, {} rejected); buttons {}; "
              "loop {}; camera pose {}; occlusion {}, output {}; missing: {}",
              fps, camera, st.connected ? "connected" : "missing", st.reports, st.lost, st.rejected(),
              dev_.buttons ? "open" : "missing", loop, world_.camera_tracked ? "tracked" : "the scene's",
              name_of(occlusion_), name_of(output_), missing);
  emit_event("status", {{"interval_s", dt}, {"render_fps", fps}, {"camera", camera},
                        {"tracker", st.connected ? "connected" : "missing"}, {"tracker_reports", st.reports},
                        {"tracker_lost", st.lost}, {"tracker_rejected", st.rejected()},
                        {"buttons", dev_.buttons ? "open" : "missing"},
                        {"loop_ticks", interaction ? nlohmann::json(interaction->loop->stats().ticks) : nlohmann::json()},
                        {"camera_pose", world_.camera_tracked ? "tracked" : "scene"},
                        {"occlusion", name_of(occlusion_)}, {"output", name_of(output_)},
                        {"camera_frames", frame_.compositor ? video_path_json(frame_.compositor->video_path()) : nullptr},
                        {"missing", missing_devices}, {"frame", frames_}});
  const bool withholding = service_.watchdog && service_.watchdog->withholding();
  if (auto sent = service_.notifier.send(fmt::format("STATUS=render {:.1f} fps; missing: {}{}", fps, missing,
                                                     withholding ? "; watchdog not fed: the real-time loop has stopped ticking" : ""));
      !sent)
    log()->warn("service status: {}", sent.error().message);
  service_.frames_at_log = frames_;
  service_.last_log_ns = now;
}

}  // namespace arkiosk::runtime
