// The appliance's devices and their watch: a device missing at the start, or lost later,
// is named on screen and looked for again every appliance.retry_s (DeviceWatch).
#include "appliance.hpp"

#include <chrono>
#include <thread>

#include <fmt/format.h>

#include "arkiosk/core/event_log.hpp"
#include "arkiosk/core/log.hpp"

namespace arkiosk::runtime {
namespace {

auto log() { return logger("run"); }

constexpr TimeNs kFrameWaitNs = 100'000'000;  // a stop is seen within this while the camera runs
// A camera that gives no frame for a while is said to have stalled, on screen and in the
// log, while the last frame stays up; one silent much longer is lost and opened again.
constexpr TimeNs kCameraStallNs = 1'000'000'000;
constexpr TimeNs kCameraLostNs = 5'000'000'000;

double seconds(TimeNs ns) { return 1e-9 * static_cast<double>(ns); }

// The tracker's counts, as its device events carry them.
nlohmann::json tracker_counts(const tracker::StreamStats& st) {
  nlohmann::json j = nlohmann::json::object();
  j["connects"] = st.connects;
  j["disconnects"] = st.disconnects;
  j["reports"] = st.reports;
  j["lost"] = st.lost;
  j["rejected"] = st.rejected();
  return j;
}

}  // namespace

// The field menu is started by hand at the box: without its camera or its buttons it
// says so and ends, where the kiosk comes up and waits for them.
Status Appliance::open_devices_at_start() {
  if (running_the_kiosk()) return {};
  const TimeNs now = monotonic_ns();
  auto buttons = open_buttons(s_, [this](const gpio::ButtonEvent& e) { dev_.presses.push(e); });
  if (!buttons) return fail(buttons.error().code, "buttons: " + buttons.error().message);
  dev_.buttons = std::move(*buttons);
  dev_.buttons_watch.up(now);
  auto camera = open_camera_source(request_.camera, s_);
  if (!camera) return tl::unexpected(camera.error());
  dev_.camera = std::move(*camera);
  dev_.camera_watch.up(now);
  dev_.last_frame_ns = now;
  size_ = dev_.camera->size();
  // The landmark to touch and the registered wireframe are drawn from the scene's camera:
  // right for the scene's own emulated camera alone.
  const bool emulated = request_.camera.empty() ? s_.camera_source == CameraSource::emulated
                                                : request_.camera == name_of(CameraSource::emulated);
  scene_camera_ = emulated && size_.width == world_.scene.size.width && size_.height == world_.scene.size.height;
  if (!scene_camera_)
    log()->warn("the camera ({}, {}x{}) is not scene {}'s emulated camera: no landmark or wireframe over the video",
                dev_.camera->describe(), size_.width, size_.height, s_.world_scene);
  return {};
}

void Appliance::watch_devices(TimeNs now) {
  watch_camera(now);
  watch_buttons(now);
  follow_tracker(now);
}

void Appliance::watch_camera(TimeNs now) {
  DeviceWatch& watch = dev_.camera_watch;
  if (!watch.due(now)) return;
  // The kiosk's camera may fill the display's buffers (camera.buffers); the field menu's
  // opens as at its start, in its own.
  const display::Display* screen = frame_.screen && running_the_kiosk() ? frame_.screen->display.get() : nullptr;
  auto camera = open_camera_source(request_.camera, s_, screen);
  if (!camera) {
    watch.down(now, camera.error().message);
    if (watch.attempts() == 1) {
      log()->warn("camera missing: {}; retrying every {} s", watch.why(), s_.appliance_retry_s);
      emit_event("device_missing", {{"device", "camera"}, {"reason", watch.why()}, {"frame", frames_}});
    }
    return;
  }
  const ImageSize got = (*camera)->size();
  if (got.width != size_.width || got.height != size_.height) {
    watch.down(now, fmt::format("{} gives {}x{} frames, camera.width and camera.height say {}x{}",
                                (*camera)->describe(), got.width, got.height, size_.width, size_.height));
    if (watch.attempts() == 1) log()->error("camera refused: {}", watch.why());
    return;
  }
  dev_.camera = std::move(*camera);
  watch.up(now);
  dev_.last_frame_ns = now;
  log()->info("camera: {} (frame {})", dev_.camera->describe(), frames_);
  emit_event("device_connected", {{"device", "camera"}, {"source", dev_.camera->describe()}, {"frame", frames_},
                                  {"connects", ++dev_.camera_connects}, {"disconnects", dev_.camera_losses}});
}

void Appliance::watch_buttons(TimeNs now) {
  DeviceWatch& watch = dev_.buttons_watch;
  if (!watch.due(now)) return;
  auto buttons = open_buttons(s_, [this](const gpio::ButtonEvent& e) { dev_.presses.push(e); });
  if (!buttons) {
    watch.down(now, buttons.error().message);
    if (watch.attempts() == 1) {
      log()->warn("buttons missing: {}; retrying every {} s", watch.why(), s_.appliance_retry_s);
      emit_event("device_missing", {{"device", "buttons"}, {"reason", watch.why()}, {"frame", frames_}});
    }
    return;
  }
  dev_.buttons = std::move(*buttons);
  watch.up(now);
  log()->info("buttons: open on {} (frame {})", s_.buttons_chip, frames_);
  emit_event("device_connected", {{"device", "buttons"}, {"chip", s_.buttons_chip}, {"frame", frames_}});
}

// The tracker's reader thread looks for it itself; this only follows what it says.
void Appliance::follow_tracker(TimeNs now) {
  DeviceWatch& watch = dev_.tracker_watch;
  const tracker::StreamStats st = dev_.tracker->stats();
  if (st.connected && !watch.present()) {
    watch.up(now);
    const std::string serial = st.device ? st.device->serial : std::string();
    log()->info("tracker: connected, {} (frame {})", serial.empty() ? std::string("?") : serial, frames_);
    nlohmann::json e = tracker_counts(st);
    e["device"] = "tracker";
    e["serial"] = serial;
    e["frame"] = frames_;
    emit_event("device_connected", e);
  } else if (!st.connected && watch.present()) {
    watch.down(now, st.disconnect_reason.empty() ? st.status : st.disconnect_reason);
    log()->warn("tracker: lost ({}) (frame {})", watch.why(), frames_);
    nlohmann::json e = tracker_counts(st);
    e["device"] = "tracker";
    e["reason"] = watch.why();
    e["frame"] = frames_;
    emit_event("device_lost", e);
  } else if (!st.connected && !st.status.empty() && st.status != watch.why()) {
    watch.down(now, st.status);
    emit_event("device_missing", {{"device", "tracker"}, {"reason", watch.why()}, {"frame", frames_}});
  }
}

// A camera that fails is lost and looked for again; the field menu, started by hand at
// the box, ends on it instead (a timeout is a stall, not a failure).
Status Appliance::next_frame(TimeNs now) {
  if (!dev_.camera) {
    // No camera: the screen still runs, at the display's rate, to say what is missing.
    std::this_thread::sleep_for(std::chrono::duration<double>(1.0 / s_.display_fps));
    return {};
  }
  auto frame = dev_.camera->next(kFrameWaitNs);
  if (frame) {
    dev_.latest = std::move(*frame);
    const TimeNs arrived = monotonic_ns();
    if (dev_.camera_stalled) {
      dev_.camera_stalled = false;
      const double after_s = seconds(arrived - dev_.last_frame_ns);
      log()->info("camera: frames again after {:.1f} s without (frame {})", after_s, frames_);
      emit_event("camera_frames_again", {{"frame", frames_}, {"after_s", after_s}});
    }
    dev_.last_frame_ns = arrived;
    ++dev_.camera_frames;
    snapshots_->on_first_frame(dev_.last_frame_ns);
    field_->on_camera_frame(dev_.latest->image, *menu_);
    return {};
  }
  const bool timed_out = frame.error().code == Errc::timeout;
  if (!timed_out && !running_the_kiosk()) return tl::unexpected(frame.error());
  const TimeNs silent = now - dev_.last_frame_ns;
  if (timed_out && !dev_.camera_stalled && silent > kCameraStallNs) {
    dev_.camera_stalled = true;
    ++dev_.camera_stalls;
    log()->warn("camera stalled: no frame for {:.1f} s (frame {})", seconds(silent), frames_);
    emit_event("camera_stalled", {{"frame", frames_}, {"without_s", seconds(silent)}, {"stalls", dev_.camera_stalls}});
  }
  const bool lost = timed_out && silent > kCameraLostNs;
  if (!timed_out || lost)
    camera_lost(now, lost ? fmt::format("no frame for {} s", kCameraLostNs / 1'000'000'000) : frame.error().message);
  return {};
}

void Appliance::camera_lost(TimeNs now, const std::string& why) {
  dev_.camera_stalled = false;
  log()->warn("camera lost: {} (frame {})", why, frames_);
  emit_event("device_lost", {{"device", "camera"}, {"reason", why}, {"frame", frames_},
                             {"connects", dev_.camera_connects}, {"disconnects", ++dev_.camera_losses}});
  dev_.latest.reset();
  dev_.camera.reset();
  if (frame_.compositor) frame_.compositor->forget_dmabufs();  // let the lost camera's buffers go
  dev_.camera_watch.down(now, why);
}

// A receiver's pose at the camera frame's capture time, while the tracker is there;
// `ahead_ns`: how far past the newest report it was predicted (0: interpolated).
std::optional<Transform> Appliance::receiver_at_frame(tracker::Receiver receiver, TimeNs* ahead_ns) const {
  if (ahead_ns) *ahead_ns = 0;
  if (!dev_.latest || !dev_.tracker_watch.present()) return std::nullopt;
  const tracker::PoseHistory& history = dev_.tracker->history(receiver);
  if (auto T = history.pose_at(dev_.latest->t_ns)) return T;
  // A frame newer than the newest report (the reports are late, the frame came first):
  // predicted at constant velocity from the last reports, up to kPredictNs ahead. A
  // held report lags the motion (a 28 ms hold while walking put the occlusion 100
  // pixels off in hil_scenario_moving_camera), and a jump to the scene's pose would be
  // far worse. A longer gap or a lost fix is not bridged: the scene's pose is used, and
  // said so.
  constexpr TimeNs kPredictNs = 200'000'000;
  TimeNs newest_ns = 0;
  auto T = history.predict(dev_.latest->t_ns, kPredictNs, 10'000'000, &newest_ns);
  if (T && ahead_ns) *ahead_ns = dev_.latest->t_ns - newest_ns;
  return T;
}

}  // namespace arkiosk::runtime
