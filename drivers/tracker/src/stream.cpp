#include "arkiosk/tracker/stream.hpp"

#include <algorithm>
#include <chrono>

#include <spdlog/fmt/fmt.h>

#include "arkiosk/core/log.hpp"
#include "arkiosk/tracker/hid_tracker.hpp"

namespace arkiosk::tracker {

TrackerStream::TrackerStream(StreamOptions options, Listener listener, RawListener raw_listener)
    : options_(std::move(options)),
      listener_(std::move(listener)),
      raw_listener_(std::move(raw_listener)) {
  if (!options_.open_source) {
    options_.open_source = [serial = options_.serial]() -> Result<std::unique_ptr<ReportSource>> {
      auto device = HidTracker::open(serial);
      if (!device) return tl::unexpected(device.error());
      return std::unique_ptr<ReportSource>(std::move(*device));
    };
  }
  thread_ = std::thread([this] { run(); });
}

TrackerStream::~TrackerStream() { stop(); }

void TrackerStream::stop() {
  stopping_ = true;
  if (thread_.joinable()) thread_.join();
}

StreamStats TrackerStream::stats() const {
  const std::lock_guard lock(stats_mutex_);
  return stats_;
}

void TrackerStream::set_status(bool connected, std::string status) {
  const std::lock_guard lock(stats_mutex_);
  stats_.connected = connected;
  stats_.status = std::move(status);
}

// What the reader thread keeps between reads.
struct TrackerStream::Reading {
  std::unique_ptr<ReportSource> device;
  ClockSync clock;
  std::chrono::milliseconds retry;
  bool have_sequence = false;  // (not std::optional: GCC 12 warns falsely about it)
  std::uint16_t last_sequence = 0;
  std::string last_open_error;
  TimeNs last_data_ns = 0;  // the last read that returned bytes, good or malformed
  bool silent = false;
};

// Lost, with the histories cleared: nothing from before may pass as fresh.
void TrackerStream::lose(const std::string& why) {
  for (auto& h : histories_) h.clear();
  pointer_button_ = false;
  {
    const std::lock_guard lock(stats_mutex_);
    stats_.disconnects++;
    stats_.disconnect_reason = why;
  }
  set_status(false, why);
}

// Opens the device at its rate; false (after a wait that doubles each time) when it failed.
bool TrackerStream::connect(Reading& r) {
  auto log = logger("tracker");
  auto opened = options_.open_source();
  if (opened) {
    if (auto rate = (*opened)->set_rate(options_.rate_hz); !rate) opened = tl::unexpected(rate.error());
  }
  if (!opened) {
    if (opened.error().message != r.last_open_error) {
      log->warn("{}; retrying", opened.error().message);
      r.last_open_error = opened.error().message;
    }
    set_status(false, opened.error().message);
    // A refused protocol version will not fix itself, but a user may swap the device:
    // keep trying, slowly.
    std::this_thread::sleep_for(r.retry);
    r.retry = std::min(r.retry * 2, options_.longest_retry);
    return false;
  }
  r.device = std::move(*opened);
  r.retry = options_.first_retry;
  r.last_open_error.clear();
  r.clock.reset();
  r.have_sequence = false;  // the histories were cleared when the last connection ended
  const DeviceInfo& info = r.device->info();
  {
    const std::lock_guard lock(stats_mutex_);
    stats_.connects++;
    stats_.device = info;
  }
  log->info("tracker {} connected at {} ({} Hz, protocol {})", info.serial, r.device->path(), info.rate_hz,
            info.protocol_version);
  set_status(true, "streaming from " + info.serial);
  r.last_data_ns = monotonic_ns();
  r.silent = false;
  return true;
}

// Nothing within the read's timeout: a slow rate, or a stalled device.
void TrackerStream::on_quiet(Reading& r) {
  {
    const std::lock_guard lock(stats_mutex_);
    stats_.read_timeouts++;
  }
  const unsigned rate = std::max(1u, r.device->info().rate_hz);
  const TimeNs limit =
      std::max<TimeNs>(std::chrono::nanoseconds(options_.silence).count(), 10 * TimeNs(1'000'000'000) / rate);
  const TimeNs quiet = monotonic_ns() - r.last_data_ns;
  if (r.silent || quiet <= limit) return;
  r.silent = true;
  const std::string why = fmt::format(
      "tracker {} at {} is connected but has sent nothing for {:.1f} s (at {} Hz): its endpoint may be "
      "stalled or its firmware hung; unplug it and plug it in again",
      r.device->info().serial, r.device->path(), double(quiet) * 1e-9, rate);
  logger("tracker")->warn("{}", why);
  lose(why);
  const std::lock_guard lock(stats_mutex_);
  stats_.silent = true;
}

// A report's bytes: parsed, stamped on the host's clock, into the histories and out.
void TrackerStream::on_bytes(Reading& r, std::span<const std::uint8_t> bytes, TimeNs read_ns) {
  r.last_data_ns = read_ns;
  if (r.silent) {
    r.silent = false;
    logger("tracker")->info("tracker {} is sending again", r.device->info().serial);
    {
      const std::lock_guard lock(stats_mutex_);
      stats_.connects++;
      stats_.silent = false;
    }
    set_status(true, "streaming from " + r.device->info().serial);
    r.have_sequence = false;  // the gap while it was silent is not a loss in transit
  }
  if (raw_listener_) raw_listener_(bytes, read_ns);
  const auto report = parse_pose_report(bytes);
  if (!report) {
    const std::lock_guard lock(stats_mutex_);
    stats_.faults[std::size_t(report.error().fault)]++;
    for (auto& h : histories_) h.add_drops(1);
    return;
  }
  std::uint64_t gap = 0;
  if (r.have_sequence) gap = static_cast<std::uint16_t>(report->sequence - r.last_sequence - 1);
  r.have_sequence = true;
  r.last_sequence = report->sequence;
  const TimeNs t = r.clock.to_host(report->device_time_us, read_ns);
  for (std::size_t i = 0; i < kReceiverCount; ++i) {
    const ReceiverPose& pose = report->receivers[i];
    if (gap > 0) histories_[i].add_drops(gap);
    histories_[i].add({t, read_ns, pose.valid && !pose.out_of_range, pose.T_tracker_receiver});
  }
  pointer_button_ = report->pointer_button;
  {
    const std::lock_guard lock(stats_mutex_);
    stats_.reports++;
    stats_.lost += gap;
  }
  if (listener_) listener_(*report, t, read_ns);
}

void TrackerStream::run() {
  Reading r;
  r.retry = options_.first_retry;
  while (!stopping_) {
    if (!r.device && !connect(r)) continue;
    auto read = r.device->read(50);
    if (!read) {
      logger("tracker")->warn("{}; reconnecting", read.error().message);
      r.device.reset();
      {
        const std::lock_guard lock(stats_mutex_);
        stats_.silent = false;
      }
      if (!r.silent) lose(read.error().message);  // a silent one was counted lost already
      continue;
    }
    if (!*read) {
      on_quiet(r);
      continue;
    }
    on_bytes(r, **read, monotonic_ns());
  }
}

}  // namespace arkiosk::tracker
