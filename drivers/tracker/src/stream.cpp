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

void TrackerStream::run() {
  auto log = logger("tracker");
  std::unique_ptr<ReportSource> device;
  ClockSync clock;
  auto retry = options_.first_retry;
  bool have_sequence = false;  // (not std::optional: GCC 12 warns falsely about it)
  std::uint16_t last_sequence = 0;
  std::string last_open_error;
  TimeNs last_data_ns = 0;  // the last read that returned bytes, good or malformed
  bool silent = false;
  // Lost, with the histories cleared: nothing from before may pass as fresh.
  auto lose = [&](const std::string& why) {
    for (auto& h : histories_) h.clear();
    pointer_button_ = false;
    {
      const std::lock_guard lock(stats_mutex_);
      stats_.disconnects++;
      stats_.disconnect_reason = why;
    }
    set_status(false, why);
  };

  while (!stopping_) {
    if (!device) {
      auto opened = options_.open_source();
      if (opened) {
        if (auto rate = (*opened)->set_rate(options_.rate_hz); !rate) {
          opened = tl::unexpected(rate.error());
        }
      }
      if (!opened) {
        if (opened.error().message != last_open_error) {
          log->warn("{}; retrying", opened.error().message);
          last_open_error = opened.error().message;
        }
        set_status(false, opened.error().message);
        // A refused protocol version will not fix itself, but a user may swap the
        // device: keep trying, slowly.
        std::this_thread::sleep_for(retry);
        retry = std::min(retry * 2, options_.longest_retry);
        continue;
      }
      device = std::move(*opened);
      retry = options_.first_retry;
      last_open_error.clear();
      clock.reset();
      have_sequence = false;  // the histories were cleared when the last connection ended
      {
        const std::lock_guard lock(stats_mutex_);
        stats_.connects++;
        stats_.device = device->info();
      }
      log->info("tracker {} connected at {} ({} Hz, protocol {})", device->info().serial,
                device->path(), device->info().rate_hz, device->info().protocol_version);
      set_status(true, "streaming from " + device->info().serial);
      last_data_ns = monotonic_ns();
      silent = false;
    }

    auto read = device->read(50);
    if (!read) {
      log->warn("{}; reconnecting", read.error().message);
      device.reset();
      {
        const std::lock_guard lock(stats_mutex_);
        stats_.silent = false;
      }
      if (!silent) lose(read.error().message);  // a silent one was counted lost already
      continue;
    }
    if (!*read) {  // nothing within the timeout: a slow rate, or a stalled device
      {
        const std::lock_guard lock(stats_mutex_);
        stats_.read_timeouts++;
      }
      const unsigned rate = std::max(1u, device->info().rate_hz);
      const TimeNs limit = std::max<TimeNs>(std::chrono::nanoseconds(options_.silence).count(),
                                            10 * TimeNs(1'000'000'000) / rate);
      const TimeNs quiet = monotonic_ns() - last_data_ns;
      if (!silent && quiet > limit) {
        silent = true;
        const std::string why = fmt::format(
            "tracker {} at {} is connected but has sent nothing for {:.1f} s (at {} Hz): its endpoint may be "
            "stalled or its firmware hung; unplug it and plug it in again",
            device->info().serial, device->path(), double(quiet) * 1e-9, rate);
        log->warn("{}", why);
        lose(why);
        const std::lock_guard lock(stats_mutex_);
        stats_.silent = true;
      }
      continue;
    }
    const TimeNs read_ns = monotonic_ns();
    last_data_ns = read_ns;
    if (silent) {
      silent = false;
      log->info("tracker {} is sending again", device->info().serial);
      {
        const std::lock_guard lock(stats_mutex_);
        stats_.connects++;
        stats_.silent = false;
      }
      set_status(true, "streaming from " + device->info().serial);
      have_sequence = false;  // the gap while it was silent is not a loss in transit
    }
    if (raw_listener_) raw_listener_(**read, read_ns);
    const auto report = parse_pose_report(**read);
    if (!report) {
      const std::lock_guard lock(stats_mutex_);
      stats_.faults[std::size_t(report.error().fault)]++;
      for (auto& h : histories_) h.add_drops(1);
      continue;
    }
    std::uint64_t gap = 0;
    if (have_sequence) gap = static_cast<std::uint16_t>(report->sequence - last_sequence - 1);
    have_sequence = true;
    last_sequence = report->sequence;
    const TimeNs t = clock.to_host(report->device_time_us, read_ns);
    for (std::size_t r = 0; r < kReceiverCount; ++r) {
      const ReceiverPose& pose = report->receivers[r];
      if (gap > 0) histories_[r].add_drops(gap);
      histories_[r].add({t, read_ns, pose.valid && !pose.out_of_range, pose.T_tracker_receiver});
    }
    pointer_button_ = report->pointer_button;
    {
      const std::lock_guard lock(stats_mutex_);
      stats_.reports++;
      stats_.lost += gap;
    }
    if (listener_) listener_(*report, t, read_ns);
  }
}

}  // namespace arkiosk::tracker
