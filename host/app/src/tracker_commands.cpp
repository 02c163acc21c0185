#include "arkiosk/app/tracker_commands.hpp"

#include <chrono>
#include <iostream>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include <nlohmann/json.hpp>

#include "arkiosk/core/log.hpp"
#include "arkiosk/tracker/hid_tracker.hpp"
#include "arkiosk/tracker/recording.hpp"
#include "arkiosk/tracker/stream.hpp"

namespace arkiosk::app {
namespace {

nlohmann::json info_json(const tracker::DeviceInfo& info) {
  return {{"serial", info.serial},
          {"protocol_version", info.protocol_version},
          {"firmware_version", std::to_string(info.firmware_version >> 8) + "." +
                                   std::to_string(info.firmware_version & 0xFF)},
          {"receivers", info.receiver_count},
          {"rate_hz", info.rate_hz},
          {"rate_range_hz", {info.min_rate_hz, info.max_rate_hz}}};
}

nlohmann::json pose_json(const tracker::ReceiverPose& pose) {
  const Quat q(pose.T_tracker_receiver.linear());
  const Vec3& p = pose.T_tracker_receiver.translation();
  return {{"valid", pose.valid},
          {"out_of_range", pose.out_of_range},
          {"position_m", {p.x(), p.y(), p.z()}},
          {"quaternion_wxyz", {q.w(), q.x(), q.y(), q.z()}}};
}

}  // namespace

int tracker_list() {
  auto found = tracker::list_trackers();
  if (!found) {
    logger("tracker")->error("{}", found.error().message);
    return 1;
  }
  nlohmann::json out = nlohmann::json::array();
  for (const auto& d : *found) out.push_back({{"path", d.path}, {"serial", d.serial}, {"product", d.product}});
  std::cout << out.dump(2) << "\n";
  if (const std::string unbound = tracker::unbound_trackers_message(*found); !unbound.empty()) {
    logger("tracker")->error("{}", unbound);
  } else if (found->empty()) {
    logger("tracker")->info("no tracker (USB 1209:000a) is attached");
  } else {
    logger("tracker")->info("{} tracker(s) attached", found->size());
  }
  return 0;
}

int tracker_info(const std::string& serial) {
  auto device = tracker::HidTracker::open(serial);
  if (!device) {
    const auto listed = tracker::list_trackers();
    const std::string unbound = listed ? tracker::unbound_trackers_message(*listed) : "";
    logger("tracker")->error("{}", unbound.empty() ? device.error().message : unbound);
    return 1;
  }
  nlohmann::json out = info_json((*device)->info());
  out["path"] = (*device)->path();
  std::cout << out.dump(2) << "\n";
  return 0;
}

int tracker_stream(const StreamRequest& request) {
  auto log = logger("tracker");
  std::mutex out_mutex;
  tracker::StreamOptions options;
  options.serial = request.serial;
  options.rate_hz = request.rate_hz;
  tracker::TrackerStream::Listener listener;
  if (request.json_samples) {
    listener = [&](const tracker::PoseReport& r, TimeNs t, TimeNs read) {
      nlohmann::json line = {{"type", "sample"},
                             {"t_ns", t},
                             {"read_ns", read},
                             {"sequence", r.sequence},
                             {"device_time_us", r.device_time_us},
                             {"pointer_button", r.pointer_button},
                             {"camera", pose_json(r.receivers[0])},
                             {"object", pose_json(r.receivers[1])},
                             {"pointer", pose_json(r.receivers[2])}};
      const std::lock_guard lock(out_mutex);
      std::cout << line.dump() << "\n";
    };
  }
  if (!request.replay.empty()) {
    auto recording = tracker::load_recording(request.replay);
    if (!recording) {
      log->error("{}", recording.error().message);
      return 1;
    }
    if (recording->truncated) log->warn("{}: the last record is cut off; playing the rest", request.replay);
    log->info("replaying {} reports from {}", recording->reports.size(), request.replay);
    auto played = std::make_shared<bool>(false);
    options.open_source = [recording = *recording, path = request.replay,
                           played]() -> Result<std::unique_ptr<tracker::ReportSource>> {
      if (*played) return fail(Errc::not_found, "the recording " + path + " has been played");
      *played = true;
      return tracker::make_replay_source(recording, path);
    };
  }
  // Recording: every raw report as read, written on the reader thread.
  std::optional<tracker::RecordingWriter> writer;
  std::mutex writer_mutex;
  std::string write_error;
  tracker::TrackerStream::RawListener raw_listener;
  if (!request.record.empty()) {
    raw_listener = [&](std::span<const std::uint8_t> bytes, TimeNs read_ns) {
      const std::lock_guard lock(writer_mutex);
      if (!writer || !write_error.empty()) return;
      if (auto ok = writer->append(read_ns, bytes); !ok) write_error = ok.error().message;
    };
  }
  tracker::TrackerStream stream(options, listener, raw_listener);
  if (!request.record.empty()) {
    // The header names the device, so wait for the handshake before the first record.
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    while (!stream.stats().device && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    const auto device = stream.stats().device;
    if (!device) {
      log->error("no tracker to record: {}", stream.stats().status);
      return 1;
    }
    auto created = tracker::RecordingWriter::create(request.record, *device);
    if (!created) {
      log->error("{}", created.error().message);
      return 1;
    }
    const std::lock_guard lock(writer_mutex);
    writer.emplace(std::move(*created));
  }
  const auto start = std::chrono::steady_clock::now();
  const auto end = start + std::chrono::duration<double>(request.seconds);
  auto next_progress = start + std::chrono::seconds(1);
  while (std::chrono::steady_clock::now() < end) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (std::chrono::steady_clock::now() >= next_progress) {
      const auto s = stream.stats();
      log->info("{}: {} reports, {} lost, {} rejected", s.connected ? "streaming" : "waiting",
                s.reports, s.lost, s.rejected());
      next_progress += std::chrono::seconds(1);
    }
  }
  stream.stop();  // so no sample line follows the statistics, and they count every one
  const auto s = stream.stats();
  const auto pointer = stream.history(tracker::Receiver::pointer).stats();
  nlohmann::json faults;
  for (std::size_t i = 0; i < s.faults.size(); ++i)
    faults[std::string(tracker::to_string(tracker::ReportFault(i)))] = s.faults[i];
  nlohmann::json summary = {{"type", "stats"},
                            {"seconds", request.seconds},
                            {"connected", s.connected},
                            {"status", s.status},
                            {"reports", s.reports},
                            {"rate_hz", pointer.rate_hz},
                            {"lost", s.lost},
                            {"rejected", faults},
                            {"connects", s.connects},
                            {"disconnects", s.disconnects},
                            {"latency_ms", {{"p50", pointer.latency_p50_ms},
                                            {"p99", pointer.latency_p99_ms}}}};
  if (s.device) summary["device"] = info_json(*s.device);
  if (writer) {
    const std::lock_guard lock(writer_mutex);
    summary["recorded"] = {{"file", request.record}, {"records", writer->records()}};
    if (auto closed = writer->close(); !closed && write_error.empty())
      write_error = closed.error().message;
    if (!write_error.empty()) {
      log->error("recording failed: {}", write_error);
      return 1;
    }
  }
  {
    const std::lock_guard lock(out_mutex);
    std::cout << (request.json_samples ? summary.dump() : summary.dump(2)) << "\n";
  }
  if (s.reports == 0) {
    log->error("no reports in {} s: {}", request.seconds, s.status);
    return 1;
  }
  return 0;
}

}  // namespace arkiosk::app
