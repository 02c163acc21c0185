#pragma once
// The tracker's reader thread: opens the device (with the handshake), reads every
// report, stamps it on CLOCK_MONOTONIC at read time, maps device time to host time,
// and fills one pose history per receiver. Gaps, malformed reports and disconnects are
// counted, never fatal: an unplugged tracker is retried with backoff, and its
// histories are cleared so no stale pose is ever served as fresh.
#include <array>
#include <atomic>
#include <chrono>
#include <functional>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <thread>

#include "arkiosk/tracker/clock_sync.hpp"
#include "arkiosk/tracker/pose_history.hpp"
#include "arkiosk/tracker/report.hpp"
#include "arkiosk/tracker/report_source.hpp"

namespace arkiosk::tracker {

struct StreamOptions {
  std::string serial;                             // empty: the only tracker attached
  SourceOpener open_source;                       // empty: the USB tracker (HidTracker)
  unsigned rate_hz = 1000;
  std::chrono::milliseconds first_retry{20};      // backoff after a failed open, doubling
  std::chrono::milliseconds longest_retry{200};   // so a replug is found within this
  // A device that stays open but sends nothing for this long, or for ten report
  // periods if that is longer, counts as lost (a stalled endpoint, a hung firmware):
  // its poses are cleared and the status says so, until it sends again.
  std::chrono::milliseconds silence{500};
};

struct StreamStats {
  bool connected = false;
  std::string status;                 // what happened last, for people
  std::uint64_t reports = 0;          // accepted reports
  std::uint64_t lost = 0;             // sequence gaps: reports that never arrived
  std::array<std::uint64_t, std::size_t(ReportFault::count_)> faults{};  // rejected, by kind
  std::uint64_t read_timeouts = 0;    // reads that found nothing within 50 ms
  std::uint64_t connects = 0;
  std::uint64_t disconnects = 0;      // connections lost, a silent device's included
  std::string disconnect_reason;      // why the last connection ended
  bool silent = false;                // open, but nothing read for StreamOptions::silence
  std::optional<DeviceInfo> device;

  std::uint64_t rejected() const {  // malformed reports of every kind
    std::uint64_t n = 0;
    for (auto f : faults) n += f;
    return n;
  }
};

class TrackerStream {
 public:
  // Called on the reader thread for each accepted report with its host time; keep it
  // short (a recorder appends to a buffer).
  using Listener = std::function<void(const PoseReport& report, TimeNs t_ns, TimeNs read_ns)>;
  // Called for every report as read, before parsing, malformed ones too (a recorder).
  using RawListener = std::function<void(std::span<const std::uint8_t> bytes, TimeNs read_ns)>;

  explicit TrackerStream(StreamOptions options, Listener listener = {},
                         RawListener raw_listener = {});
  ~TrackerStream();  // stops the thread
  // Stops reading and joins the reader thread: no listener call comes after it returns.
  // Statistics and histories stay readable. Idempotent.
  void stop();
  TrackerStream(const TrackerStream&) = delete;
  TrackerStream& operator=(const TrackerStream&) = delete;

  const PoseHistory& history(Receiver r) const { return histories_[std::size_t(r)]; }
  bool pointer_button() const { return pointer_button_; }
  StreamStats stats() const;

 private:
  struct Reading;  // the reader thread's own state (stream.cpp)
  void run();
  bool connect(Reading& r);
  void on_quiet(Reading& r);
  void on_bytes(Reading& r, std::span<const std::uint8_t> bytes, TimeNs read_ns);
  void lose(const std::string& why);
  void set_status(bool connected, std::string status);

  StreamOptions options_;
  Listener listener_;
  RawListener raw_listener_;
  std::array<PoseHistory, kReceiverCount> histories_;
  std::atomic<bool> pointer_button_{false};
  std::atomic<bool> stopping_{false};
  mutable std::mutex stats_mutex_;
  StreamStats stats_;
  std::thread thread_;
};

}  // namespace arkiosk::tracker
