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

namespace {

// Each report as a JSON line on stdout (--json-samples), `out_mutex` held.
tracker::TrackerStream::Listener sample_printer(std::mutex& out_mutex) {
  return [&out_mutex](const tracker::PoseReport& r, TimeNs t, TimeNs read) {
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

// A recording played once as the tracker (--replay).
Result<tracker::SourceOpener> replay_of(const std::string& path) {
  auto recording = tracker::load_recording(path);
  if (!recording) return tl::unexpected(recording.error());
  auto log = logger("tracker");
  if (recording->truncated) log->warn("{}: the last record is cut off; playing the rest", path);
  log->info("replaying {} reports from {}", recording->reports.size(), path);
  auto played = std::make_shared<bool>(false);
  return [recording = *recording, path, played]() -> Result<std::unique_ptr<tracker::ReportSource>> {
    if (*played) return fail(Errc::not_found, "the recording " + path + " has been played");
    *played = true;
    return tracker::make_replay_source(recording, path);
  };
}

// Recording (--record): every raw report as read, written on the reader thread.
class Recorder {
 public:
  tracker::TrackerStream::RawListener listener() {
    return [this](std::span<const std::uint8_t> bytes, TimeNs read_ns) {
      const std::lock_guard lock(mutex_);
      if (!writer_ || !error_.empty()) return;
      if (auto ok = writer_->append(read_ns, bytes); !ok) error_ = ok.error().message;
    };
  }
  // The header names the device, so it waits for the handshake before the first record.
  Status start(const std::string& path, const tracker::TrackerStream& stream) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    while (!stream.stats().device && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    const auto device = stream.stats().device;
    if (!device) return fail(Errc::not_found, "no tracker to record: " + stream.stats().status);
    auto created = tracker::RecordingWriter::create(path, *device);
    if (!created) return tl::unexpected(created.error());
    const std::lock_guard lock(mutex_);
    writer_.emplace(std::move(*created));
    return {};
  }
  // Closes the file: its figures for the summary, or why the recording failed.
  Result<nlohmann::json> finish(const std::string& path) {
    const std::lock_guard lock(mutex_);
    if (!writer_) return nlohmann::json();
    nlohmann::json recorded = {{"file", path}, {"records", writer_->records()}};
    if (auto closed = writer_->close(); !closed && error_.empty()) error_ = closed.error().message;
    if (!error_.empty()) return fail(Errc::io, "recording failed: " + error_);
    return recorded;
  }

 private:
  std::mutex mutex_;
  std::optional<tracker::RecordingWriter> writer_;
  std::string error_;
};

nlohmann::json stream_summary(const StreamRequest& request, const tracker::TrackerStream& stream) {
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
                            {"latency_ms", {{"p50", pointer.latency_p50_ms}, {"p99", pointer.latency_p99_ms}}}};
  if (s.device) summary["device"] = info_json(*s.device);
  return summary;
}

// A progress line a second until `seconds` have passed.
void stream_for(double seconds, const tracker::TrackerStream& stream) {
  const auto start = std::chrono::steady_clock::now();
  const auto end = start + std::chrono::duration<double>(seconds);
  auto next_progress = start + std::chrono::seconds(1);
  while (std::chrono::steady_clock::now() < end) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (std::chrono::steady_clock::now() < next_progress) continue;
    const auto s = stream.stats();
    logger("tracker")->info("{}: {} reports, {} lost, {} rejected", s.connected ? "streaming" : "waiting", s.reports,
                            s.lost, s.rejected());
    next_progress += std::chrono::seconds(1);
  }
}

}  // namespace

int tracker_stream(const StreamRequest& request) {
  auto log = logger("tracker");
  const auto failed = [&](const Error& e) {
    log->error("{}", e.message);
    return 1;
  };
  std::mutex out_mutex;
  tracker::StreamOptions options;
  options.serial = request.serial;
  options.rate_hz = request.rate_hz;
  if (!request.replay.empty()) {
    auto replay = replay_of(request.replay);
    if (!replay) return failed(replay.error());
    options.open_source = std::move(*replay);
  }
  Recorder recorder;
  tracker::TrackerStream stream(options, request.json_samples ? sample_printer(out_mutex) : nullptr,
                                request.record.empty() ? nullptr : recorder.listener());
  if (!request.record.empty())
    if (auto ok = recorder.start(request.record, stream); !ok) return failed(ok.error());
  stream_for(request.seconds, stream);
  stream.stop();  // so no sample line follows the statistics, and they count every one
  nlohmann::json summary = stream_summary(request, stream);
  auto recorded = recorder.finish(request.record);
  if (!recorded) return failed(recorded.error());
  if (!recorded->is_null()) summary["recorded"] = *recorded;
  {
    const std::lock_guard lock(out_mutex);
    std::cout << (request.json_samples ? summary.dump() : summary.dump(2)) << "\n";
  }
  const auto s = stream.stats();
  if (s.reports == 0) {
    log->error("no reports in {} s: {}", request.seconds, s.status);
    return 1;
  }
  return 0;
}

void add_tracker_commands(CLI::App& tracker, const std::function<void(CLI::App*, Action)>& set_action) {
  auto serial = std::make_shared<std::string>();
  set_action(tracker.add_subcommand("list", "list attached trackers (JSON)"),
             [](const Settings&) { return tracker_list(); });
  auto* info = tracker.add_subcommand("info", "open a tracker, do the handshake, print INFO");
  info->add_option("--serial", *serial, "which tracker, when several are attached");
  set_action(info, [serial](const Settings&) { return tracker_info(*serial); });
  auto stream_request = std::make_shared<StreamRequest>();
  auto* stream = tracker.add_subcommand("stream", "stream poses and print statistics");
  stream->add_option("--serial", stream_request->serial, "which tracker");
  stream->add_option("--seconds", stream_request->seconds, "how long")->check(CLI::Range(0.1, 86400.0));
  stream->add_option("--rate", stream_request->rate_hz, "report rate, Hz")->check(CLI::Range(1, 1000));
  stream->add_flag("--json", stream_request->json_samples, "one JSON line per report, then the statistics");
  stream->add_option("--replay", stream_request->replay, "play a recording instead of the device")
      ->check(CLI::ExistingFile);
  set_action(stream, [stream_request](const Settings&) { return tracker_stream(*stream_request); });
  auto record_request = std::make_shared<StreamRequest>();
  auto* record = tracker.add_subcommand("record", "record the tracker's reports to a file");
  record->add_option("file", record_request->record, "the recording to write")->required();
  record->add_option("--serial", record_request->serial, "which tracker");
  record->add_option("--seconds", record_request->seconds, "how long")->check(CLI::Range(0.1, 86400.0));
  record->add_option("--rate", record_request->rate_hz, "report rate, Hz")->check(CLI::Range(1, 1000));
  set_action(record, [record_request](const Settings&) { return tracker_stream(*record_request); });
}

}  // namespace arkiosk::app
