#include "arkiosk/hil_gpio/gpio_chip_emulator.hpp"

#include <fcntl.h>
#include <linux/gpio.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <future>
#include <mutex>
#include <thread>

#include <umockdev.h>

#include "arkiosk/hil_umockdev/testbed.hpp"

namespace arkiosk::hil {
namespace {

void copy_name(char (&out)[GPIO_MAX_NAME_SIZE], const std::string& s) {
  std::memset(out, 0, sizeof out);
  std::memcpy(out, s.data(), std::min(s.size(), sizeof out - 1));
}

}  // namespace

struct GpioChipEmulator::Impl {
  // One line: its level, its event request, and the node that carries its events (an
  // emulated device of its own, so that the fd handed out answers read and ioctl).
  struct Line {
    Impl* impl = nullptr;
    unsigned offset = 0;
    std::string name, node;  // node: "/dev/arkiosk-gpio-line0"
    bool high = true;
    bool requested = false;
    std::uint32_t eventflags = 0, handleflags = 0;
    std::string consumer;
    std::deque<gpioevent_data> queue;
    UMockdevIoctlClient* pending_read = nullptr;
    int fifo = -1;  // our end of the node: one byte per queued event (readiness for poll)
    UMockdevIoctlBase* handler = nullptr;
  };

  GpioChipOptions options;
  SharedTestbed testbed;  // the process's, shared with any other emulated device in it
  UMockdevIoctlBase* chip_handler = nullptr;
  GMainContext* context = nullptr;
  std::string root;
  std::thread glib_thread, script_thread;
  std::atomic<bool> stopping{false};

  mutable std::mutex mutex;  // guards the lines and the counters
  std::vector<std::unique_ptr<Line>> lines;
  GpioChipCounters counters;

  std::mutex script_mutex;  // one script at a time
  std::condition_variable script_done, script_stop;
  bool playing = false, stop_script = false;

  std::string chip_node() const { return "/dev/" + options.name; }
  std::string chip_sysfs() const { return "/sys/devices/platform/arkiosk-gpio/" + options.name; }

  // ---- the chip's ioctls, on the glib thread ------------------------------------
  static gboolean on_chip_ioctl(UMockdevIoctlBase*, UMockdevIoctlClient* client, gpointer self) {
    auto* impl = static_cast<Impl*>(self);
    const std::lock_guard lock(impl->mutex);
    const unsigned long request = umockdev_ioctl_client_get_request(client);
    UMockdevIoctlData* arg = umockdev_ioctl_client_get_arg(client);
    if (request == GPIO_GET_CHIPINFO_IOCTL) {
      UMockdevIoctlData* d = umockdev_ioctl_data_resolve(arg, 0, sizeof(gpiochip_info), nullptr);
      if (d == nullptr) {  // the client's buffer could not be read
        umockdev_ioctl_client_complete(client, -1, EFAULT);
        return TRUE;
      }
      auto* info = reinterpret_cast<gpiochip_info*>(d->data);
      copy_name(info->name, impl->options.name);
      copy_name(info->label, impl->options.label);
      info->lines = static_cast<std::uint32_t>(impl->lines.size());
      umockdev_ioctl_client_complete(client, 0, 0);
    } else if (request == GPIO_GET_LINEINFO_IOCTL) {
      UMockdevIoctlData* d = umockdev_ioctl_data_resolve(arg, 0, sizeof(gpioline_info), nullptr);
      if (d == nullptr) {  // the client's buffer could not be read
        umockdev_ioctl_client_complete(client, -1, EFAULT);
        return TRUE;
      }
      auto* info = reinterpret_cast<gpioline_info*>(d->data);
      if (info->line_offset >= impl->lines.size()) {
        umockdev_ioctl_client_complete(client, -1, EINVAL);
        return TRUE;
      }
      const Line& line = *impl->lines[info->line_offset];
      info->flags = line.requested ? GPIOLINE_FLAG_KERNEL : 0;  // "used", as the kernel reports a requested line
      if (line.requested && (line.handleflags & GPIOHANDLE_REQUEST_ACTIVE_LOW)) info->flags |= GPIOLINE_FLAG_ACTIVE_LOW;
      copy_name(info->name, line.name);
      copy_name(info->consumer, line.requested ? line.consumer : std::string());
      umockdev_ioctl_client_complete(client, 0, 0);
    } else if (request == GPIO_GET_LINEEVENT_IOCTL) {
      UMockdevIoctlData* d = umockdev_ioctl_data_resolve(arg, 0, sizeof(gpioevent_request), nullptr);
      if (d == nullptr) {  // the client's buffer could not be read
        umockdev_ioctl_client_complete(client, -1, EFAULT);
        return TRUE;
      }
      auto* req = reinterpret_cast<gpioevent_request*>(d->data);
      if (req->lineoffset >= impl->lines.size() || (req->handleflags & GPIOHANDLE_REQUEST_OUTPUT) ||
          (req->eventflags & ~GPIOEVENT_REQUEST_BOTH_EDGES) != 0 || req->eventflags == 0) {
        umockdev_ioctl_client_complete(client, -1, EINVAL);
        return TRUE;
      }
      // A line already requested may be requested again (the kernel says EBUSY): the
      // emulator cannot see a client close its event fd (notes/hil-umockdev.md), so it
      // takes a new request as the old one's end.
      Line& line = *impl->lines[req->lineoffset];
      // The event fd: the line's own emulated node, opened here, in the client's
      // process (which is ours), so that the fd number means the same to it.
      const int fd = ::open(line.node.c_str(), O_RDWR | O_CLOEXEC);
      if (fd < 0) {
        umockdev_ioctl_client_complete(client, -1, EIO);
        return TRUE;
      }
      line.requested = true;
      line.eventflags = req->eventflags;
      line.handleflags = req->handleflags;
      line.consumer.assign(req->consumer_label, strnlen(req->consumer_label, sizeof req->consumer_label));
      impl->drain(line);
      req->fd = fd;
      ++impl->counters.requests;
      umockdev_ioctl_client_complete(client, 0, 0);
    } else {
      umockdev_ioctl_client_complete(client, -1, ENOTTY);
    }
    return TRUE;
  }

  // ---- a line's event node: reads give events, one ioctl gives the level ----------
  static gboolean on_line_read(UMockdevIoctlBase*, UMockdevIoctlClient* client, gpointer self) {
    auto* line = static_cast<Line*>(self);
    const std::lock_guard lock(line->impl->mutex);
    if (!line->queue.empty()) {
      complete_read(*line, client);
      return TRUE;
    }
    if (line->pending_read != nullptr) {
      umockdev_ioctl_client_complete(client, -1, EBUSY);
      return TRUE;
    }
    line->pending_read = static_cast<UMockdevIoctlClient*>(g_object_ref(client));
    return TRUE;
  }

  static gboolean on_line_ioctl(UMockdevIoctlBase*, UMockdevIoctlClient* client, gpointer self) {
    auto* line = static_cast<Line*>(self);
    const std::lock_guard lock(line->impl->mutex);
    const unsigned long request = umockdev_ioctl_client_get_request(client);
    if (request == GPIOHANDLE_GET_LINE_VALUES_IOCTL) {
      UMockdevIoctlData* arg = umockdev_ioctl_client_get_arg(client);
      UMockdevIoctlData* d = umockdev_ioctl_data_resolve(arg, 0, sizeof(gpiohandle_data), nullptr);
      if (d == nullptr) {  // the client's buffer could not be read
        umockdev_ioctl_client_complete(client, -1, EFAULT);
        return TRUE;
      }
      auto* values = reinterpret_cast<gpiohandle_data*>(d->data);
      std::memset(values, 0, sizeof *values);
      const bool active_low = line->handleflags & GPIOHANDLE_REQUEST_ACTIVE_LOW;
      values->values[0] = static_cast<std::uint8_t>(line->high != active_low);
      umockdev_ioctl_client_complete(client, 0, 0);
    } else {
      umockdev_ioctl_client_complete(client, -1, ENOTTY);
    }
    return TRUE;
  }

  // Hands the client as many whole queued events as its buffer holds.
  static void complete_read(Line& line, UMockdevIoctlClient* client) {  // mutex held
    UMockdevIoctlData* arg = umockdev_ioctl_client_get_arg(client);
    const std::size_t room = static_cast<std::size_t>(arg->data_len) / sizeof(gpioevent_data);
    std::size_t n = 0;
    while (n < room && !line.queue.empty()) {
      std::memcpy(arg->data + n * sizeof(gpioevent_data), &line.queue.front(), sizeof(gpioevent_data));
      line.queue.pop_front();
      char byte;
      if (::read(line.fifo, &byte, 1) != 1) { /* the byte of a drained event */ }
      ++n;
    }
    umockdev_ioctl_client_complete(client, static_cast<glong>(n * sizeof(gpioevent_data)), 0);
  }

  void drain(Line& line) {  // mutex held: a new request starts with no events
    while (!line.queue.empty()) {
      line.queue.pop_front();
      char byte;
      if (::read(line.fifo, &byte, 1) != 1) break;
    }
  }

  // `t_ns`: the event's stamp, the time the level changed (a script's own time, so that
  // a late-running script thread does not move its edges).
  void set_level(unsigned offset, bool high, TimeNs t_ns) {
    const std::lock_guard lock(mutex);
    if (offset >= lines.size()) return;
    Line& line = *lines[offset];
    if (line.high == high) return;
    line.high = high;
    ++counters.edges;
    const bool active_low = line.handleflags & GPIOHANDLE_REQUEST_ACTIVE_LOW;
    const bool rising = high != active_low;  // as the requester sees the line
    const std::uint32_t wanted = rising ? GPIOEVENT_REQUEST_RISING_EDGE : GPIOEVENT_REQUEST_FALLING_EDGE;
    if (!line.requested || !(line.eventflags & wanted)) return;
    gpioevent_data ev{};
    ev.timestamp = static_cast<std::uint64_t>(t_ns);  // CLOCK_MONOTONIC: the kernel's v1 clock since 5.7
    ev.id = rising ? GPIOEVENT_EVENT_RISING_EDGE : GPIOEVENT_EVENT_FALLING_EDGE;
    line.queue.push_back(ev);
    ++counters.events_queued;
    const char one = 1;
    if (::write(line.fifo, &one, 1) != 1) { /* a full FIFO still leaves the event queued */ }
    if (line.pending_read != nullptr) {
      UMockdevIoctlClient* client = line.pending_read;
      line.pending_read = nullptr;
      complete_read(line, client);
      g_object_unref(client);
    }
  }

  Status add_nodes() {
    // "\\n": the dev file ends with a newline, as the kernel writes it (libgpiod drops
    // its last byte before comparing it with the node's number). No "N:" line: umockdev
    // would make the node a link to a pty of its own, which libgpiod cannot use and
    // which umockdev allows only once per node name in a testbed's life (the chip could
    // not start again while another emulator keeps the shared testbed).
    const std::string tree = "P: " + chip_sysfs().substr(4) + "\nE: SUBSYSTEM=gpio\nE: DEVNAME=" + chip_node() +
                             "\nA: dev=254:0\\n\n";
    if (auto added = testbed.add_from_string(tree); !added)
      return fail(Errc::device, "emulated GPIO chip: cannot build its sysfs: " + added.error().message);
    sysfs_added = true;
    const auto make_fifo = [&](const std::string& node) -> Result<int> {
      auto fd = testbed.make_fifo_node(node);
      if (!fd) return fail(fd.error().code, "emulated GPIO chip: " + fd.error().message);
      return fd;
    };
    // The chip's node is a FIFO (libgpiod resolves links and wants the node's own name);
    // umockdev's faked stat reports it as the character device 254:0 (its /dev/.node
    // entry), which libgpiod matches against sysfs.
    auto chip_fifo = make_fifo(chip_node());
    if (!chip_fifo) return tl::unexpected(chip_fifo.error());
    chip_fifo_fd = *chip_fifo;
    for (auto& line : lines) {
      auto fd = make_fifo(line->node);
      if (!fd) return tl::unexpected(fd.error());
      line->fifo = *fd;
    }
    return {};
  }

  // Takes out of the testbed what this chip put there (the testbed may outlive it, for
  // another emulated device): its sysfs, its node, its lines' nodes.
  void remove_nodes() {
    for (auto& line : lines) {
      if (line->fifo < 0) continue;  // not made: maybe another chip's of the same name
      ::close(line->fifo);
      line->fifo = -1;
      testbed.remove_node(line->node);
    }
    if (chip_fifo_fd >= 0) ::close(chip_fifo_fd);
    chip_fifo_fd = -1;
    if (sysfs_added) testbed.remove_device(chip_sysfs());  // with the chip's node
    sysfs_added = false;
  }

  int chip_fifo_fd = -1;
  bool sysfs_added = false;

  void play(std::vector<ScriptedPress> presses) {
    struct Edge {
      TimeNs t;
      unsigned line;
      bool high;
    };
    std::vector<Edge> edges;
    const TimeNs start = monotonic_ns();
    const bool pressed_level = !options.idle_high;
    const auto ms = [](double v) { return static_cast<TimeNs>(v * 1e6); };
    for (const auto& p : presses) {
      const auto chatter = [&](TimeNs t0, bool final) {
        const TimeNs step = std::max<TimeNs>(ms(p.bounce_step_ms), 10'000);
        bool level = final;
        TimeNs t = t0;
        for (; t < t0 + ms(p.bounce_ms); t += step) {
          edges.push_back({t, p.line, level});
          level = !level;
        }
        edges.push_back({std::max(t, t0), p.line, final});
      };
      chatter(start + ms(p.at_ms), pressed_level);
      chatter(start + ms(p.at_ms + p.hold_ms), !pressed_level);
    }
    std::stable_sort(edges.begin(), edges.end(), [](const Edge& a, const Edge& b) { return a.t < b.t; });
    for (const Edge& e : edges) {
      const TimeNs wait = e.t - monotonic_ns();
      if (wait > 0) {
        std::unique_lock lock(script_mutex);
        if (script_stop.wait_for(lock, std::chrono::nanoseconds(wait), [&] { return stop_script; })) break;
      }
      set_level(e.line, e.high, e.t);
    }
  }
};

Result<std::unique_ptr<GpioChipEmulator>> GpioChipEmulator::start(GpioChipOptions options) {
  if (options.line_names.empty() || options.line_names.size() > 64)
    return fail(Errc::invalid_argument, "emulated GPIO chip: 1 to 64 lines");
  auto impl = std::make_unique<Impl>();
  impl->options = std::move(options);
  if (auto preload = impl->testbed.require_preload("the emulated GPIO chip"); !preload)
    return tl::unexpected(preload.error());
  impl->root = impl->testbed.root_dir();
  for (std::size_t i = 0; i < impl->options.line_names.size(); ++i) {
    auto line = std::make_unique<Impl::Line>();
    line->impl = impl.get();
    line->offset = static_cast<unsigned>(i);
    line->name = impl->options.line_names[i];
    line->node = "/dev/arkiosk-" + impl->options.name + "-line" + std::to_string(i);
    line->high = impl->options.idle_high;
    impl->lines.push_back(std::move(line));
  }
  if (auto ok = impl->add_nodes(); !ok) {
    impl->remove_nodes();
    return tl::unexpected(ok.error());
  }
  // umockdev answers ioctls in the main context that was the thread's default when a
  // handler was attached: attach and iterate on a thread of our own.
  impl->context = g_main_context_new();
  std::promise<Status> attached;
  Impl* raw = impl.get();
  impl->glib_thread = std::thread([raw, &attached] {
    g_main_context_push_thread_default(raw->context);
    raw->chip_handler = umockdev_ioctl_base_new();
    g_signal_connect(raw->chip_handler, "handle-ioctl", G_CALLBACK(Impl::on_chip_ioctl), raw);
    Status ok = raw->testbed.attach_ioctl(raw->chip_node(), raw->chip_handler);
    for (auto& line : raw->lines) {
      line->handler = umockdev_ioctl_base_new();
      g_signal_connect(line->handler, "handle-ioctl", G_CALLBACK(Impl::on_line_ioctl), line.get());
      g_signal_connect(line->handler, "handle-read", G_CALLBACK(Impl::on_line_read), line.get());
      if (ok) ok = raw->testbed.attach_ioctl(line->node, line->handler);
    }
    attached.set_value(ok);
    while (!raw->stopping) g_main_context_iteration(raw->context, TRUE);
    while (g_main_context_iteration(raw->context, FALSE)) {
    }  // what was queued before the stop (a failed read's answer)
    g_main_context_pop_thread_default(raw->context);
  });
  if (auto ok = attached.get_future().get(); !ok) {
    std::unique_ptr<GpioChipEmulator> cleanup(new GpioChipEmulator(std::move(impl)));
    return fail(Errc::device, "emulated GPIO chip: " + ok.error().message);
  }
  return std::unique_ptr<GpioChipEmulator>(new GpioChipEmulator(std::move(impl)));
}

GpioChipEmulator::GpioChipEmulator(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

// Destroy the emulator after the driver that uses it: umockdev's preload aborts a
// client whose node's handler has gone.
GpioChipEmulator::~GpioChipEmulator() {
  {
    const std::lock_guard lock(impl_->script_mutex);
    impl_->stop_script = true;
  }
  impl_->script_stop.notify_all();
  if (impl_->script_thread.joinable()) impl_->script_thread.join();
  {
    // A read still waiting fails, while the glib loop runs to hand that answer over.
    const std::lock_guard lock(impl_->mutex);
    for (auto& line : impl_->lines) {
      if (line->pending_read) {
        umockdev_ioctl_client_complete(line->pending_read, -1, ENODEV);
        g_object_unref(line->pending_read);
        line->pending_read = nullptr;
      }
    }
  }
  impl_->stopping = true;
  g_main_context_wakeup(impl_->context);
  if (impl_->glib_thread.joinable()) impl_->glib_thread.join();
  // Only the chip's own nodes: the testbed may serve another emulated device's too.
  impl_->testbed.detach_ioctl(impl_->chip_node());
  if (impl_->chip_handler) g_object_unref(impl_->chip_handler);
  for (auto& line : impl_->lines) {
    impl_->testbed.detach_ioctl(line->node);
    if (line->handler) g_object_unref(line->handler);
  }
  impl_->remove_nodes();
  g_main_context_unref(impl_->context);
}

void GpioChipEmulator::set_level(unsigned line, bool high) { impl_->set_level(line, high, monotonic_ns()); }

bool GpioChipEmulator::level(unsigned line) const {
  const std::lock_guard lock(impl_->mutex);
  return line < impl_->lines.size() && impl_->lines[line]->high;
}

void GpioChipEmulator::play(std::vector<ScriptedPress> presses) {
  wait_until_played();
  if (impl_->script_thread.joinable()) impl_->script_thread.join();
  {
    const std::lock_guard lock(impl_->script_mutex);
    impl_->playing = true;
  }
  Impl* raw = impl_.get();
  impl_->script_thread = std::thread([raw, presses = std::move(presses)]() mutable {
    raw->play(std::move(presses));
    const std::lock_guard lock(raw->script_mutex);
    raw->playing = false;
    raw->script_done.notify_all();
  });
}

void GpioChipEmulator::wait_until_played() {
  std::unique_lock lock(impl_->script_mutex);
  impl_->script_done.wait(lock, [&] { return !impl_->playing; });
}

GpioChipCounters GpioChipEmulator::counters() const {
  const std::lock_guard lock(impl_->mutex);
  return impl_->counters;
}

std::string GpioChipEmulator::root_dir() const { return impl_->root; }

}  // namespace arkiosk::hil
