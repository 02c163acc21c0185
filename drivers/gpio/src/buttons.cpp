// GpioButtons: the four lines through the LineEvents adapter, a debouncer each, and a
// reader thread that sleeps in poll() until an edge comes or a debouncer's deadline.
#include <poll.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <mutex>
#include <thread>

#include "arkiosk/core/log.hpp"
#include "line_events.hpp"

namespace arkiosk::gpio {

struct GpioButtons::Impl {
  ButtonsConfig config;
  Listener listener;
  std::array<std::unique_ptr<detail::LineEvents>, kButtonCount> lines;
  std::array<Debouncer, kButtonCount> debouncers;
  int wake_fd = -1;  // an eventfd: stop() wakes the thread out of poll()
  std::atomic<bool> stopping{false};
  std::thread thread;
  mutable std::mutex stats_mutex;
  ButtonsStats stats;

  ~Impl() {
    if (wake_fd >= 0) ::close(wake_fd);
  }

  void set_status(std::string s, bool error) {
    const std::lock_guard lock(stats_mutex);
    if (error) ++stats.read_errors;
    stats.status = std::move(s);
  }

  // Deadlines (long press, repeats) are taken this late: an edge the kernel stamped just
  // before now may not be readable yet, and a repeat must not pass a release.
  static constexpr TimeNs kEdgeLatencyNs = 5'000'000;

  void run() {
    std::array<pollfd, kButtonCount + 1> fds{};
    for (std::size_t i = 0; i < kButtonCount; ++i) fds[i] = {lines[i]->fd(), POLLIN, 0};
    fds[kButtonCount] = {wake_fd, POLLIN, 0};
    detail::RawEdge edges[16];
    Debouncer::Transition transitions[3];
    while (!stopping.load()) {
      TimeNs deadline = Debouncer::kNever;
      for (const auto& d : debouncers) deadline = std::min(deadline, d.next_deadline());
      int timeout_ms = 1000;
      if (deadline != Debouncer::kNever) {
        const TimeNs wait = deadline + kEdgeLatencyNs - monotonic_ns();
        timeout_ms = wait <= 0 ? 0 : static_cast<int>(std::min<TimeNs>((wait + 999'999) / 1'000'000, 1000));
      }
      const int ready = ::poll(fds.data(), fds.size(), timeout_ms);
      if (ready < 0 && errno != EINTR) {
        set_status(std::string("poll failed: ") + std::strerror(errno), true);
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
        continue;
      }
      std::uint64_t edge_count = 0, delivered = 0;
      const auto deliver = [&](std::size_t i, TimeNs until) {
        const std::size_t n = debouncers[i].advance(until, transitions);
        for (std::size_t k = 0; k < n; ++k) {
          if (listener) listener({static_cast<Button>(i), transitions[k].action, transitions[k].t_ns});
          ++delivered;
        }
      };
      bool broken = false;
      for (std::size_t i = 0; i < kButtonCount && ready > 0; ++i) {
        if (!(fds[i].revents & (POLLIN | POLLERR | POLLHUP))) continue;
        auto n = lines[i]->read(edges);
        if (!n) {
          set_status(n.error().message, true);
          broken = true;
          continue;
        }
        // Each edge in its time: what was due before it first (a quick tap whose press
        // and release arrive together is still a press and a release).
        for (std::size_t e = 0; e < *n; ++e) {
          deliver(i, edges[e].t_ns);
          debouncers[i].edge(edges[e].t_ns, edges[e].high != config.lines[i].active_low);
        }
        edge_count += *n;
      }
      const TimeNs now = monotonic_ns() - kEdgeLatencyNs;
      for (std::size_t i = 0; i < kButtonCount; ++i) deliver(i, now);
      if (edge_count || delivered) {
        std::uint64_t lost = 0;
        for (const auto& line : lines) lost += line->lost();
        const std::lock_guard lock(stats_mutex);
        stats.edges += edge_count;
        stats.events += delivered;
        stats.lost_edges = lost;
      }
      if (broken) std::this_thread::sleep_for(std::chrono::milliseconds(100));  // not a busy loop on a broken line
    }
  }
};

Result<std::unique_ptr<GpioButtons>> GpioButtons::open(const ButtonsConfig& config, Listener listener) {
  auto impl = std::make_unique<Impl>();
  impl->config = config;
  impl->listener = std::move(listener);
  for (std::size_t i = 0; i < kButtonCount; ++i) {
    const auto button = std::string(to_string(static_cast<Button>(i)));
    if (auto ok = check_timing(config.timing[i]); !ok)
      return fail(Errc::invalid_argument, "button '" + button + "': " + ok.error().message);
    auto line = detail::open_line_events(config.lines[i], config.consumer);
    if (!line) return fail(line.error().code, "button '" + button + "': " + line.error().message);
    auto level = (*line)->level();
    if (!level) return fail(level.error().code, "button '" + button + "': " + level.error().message);
    impl->debouncers[i] = Debouncer(config.timing[i], *level != config.lines[i].active_low);
    impl->lines[i] = std::move(*line);
  }
  impl->wake_fd = ::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
  if (impl->wake_fd < 0) return fail(Errc::io, std::string("buttons: eventfd: ") + std::strerror(errno));
  impl->stats.status = "reading " + impl->lines[0]->name() + " and 3 more";
  Impl* raw = impl.get();
  impl->thread = std::thread([raw] { raw->run(); });
  return std::unique_ptr<GpioButtons>(new GpioButtons(std::move(impl)));
}

GpioButtons::GpioButtons(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

GpioButtons::~GpioButtons() { stop(); }

void GpioButtons::stop() {
  if (!impl_ || !impl_->thread.joinable()) return;
  impl_->stopping = true;
  const std::uint64_t one = 1;
  [[maybe_unused]] const auto n = ::write(impl_->wake_fd, &one, sizeof one);
  impl_->thread.join();
}

std::string library_version() { return detail::library_version(); }

ButtonsStats GpioButtons::stats() const {
  const std::lock_guard lock(impl_->stats_mutex);
  return impl_->stats;
}

}  // namespace arkiosk::gpio
