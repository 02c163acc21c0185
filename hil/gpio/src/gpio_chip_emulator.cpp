#include "arkiosk/hil_gpio/gpio_chip_emulator.hpp"

#include <fcntl.h>
#include <linux/gpio.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <future>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include <umockdev.h>

#include "arkiosk/hil_umockdev/testbed.hpp"
#include "gpio_v2_config.hpp"

namespace arkiosk::hil {
namespace {

void copy_name(char (&out)[GPIO_MAX_NAME_SIZE], const std::string& s) {
  std::memset(out, 0, sizeof out);
  std::memcpy(out, s.data(), std::min(s.size(), sizeof out - 1));
}

template <typename T, std::size_t N>
bool zero(const T (&words)[N]) {
  return std::all_of(std::begin(words), std::end(words), [](T w) { return w == 0; });
}

}  // namespace

struct GpioChipEmulator::Impl {
  // An event as a reader gets it: gpioevent_data for a v1 request, gpio_v2_line_event
  // for a v2 one.
  struct Event {
    std::array<std::uint8_t, sizeof(gpio_v2_line_event)> bytes{};
    std::size_t size = 0;
  };

  // One line: its level, the request that holds it, and the node that carries its
  // events (an emulated device of its own, so that the fd handed out answers read and
  // ioctl). A v2 request of several lines is carried by its first line's node: that
  // line (the leader) holds the request's members, numbering and queue.
  struct Line {
    Impl* impl = nullptr;
    unsigned offset = 0;
    std::string name, node;  // node: "/dev/arkiosk-gpiochip0-line0"
    bool high = true;
    int abi = 0;  // who holds it: 0 nobody, 1 a v1 event request, 2 a v2 line request
    std::uint32_t eventflags = 0, handleflags = 0;  // v1
    gpio_v2::LineSettings settings;                 // v2
    unsigned leader = 0;                            // v2: the line whose node carries the request
    std::uint32_t line_seqno = 0;                   // v2: this line's events so far
    std::string consumer;
    // The request's own, on its leader (a v1 request's line leads itself):
    std::vector<unsigned> members;  // the offsets, in the request's order (v1: its one line)
    std::uint32_t seqno = 0;        // v2: the request's events so far
    std::size_t capacity = 16;      // the kernel's queue: the oldest event goes when it is full
    std::deque<Event> queue;
    unsigned generation = 0;        // bumped by each request: an older fd of the node is stale
    UMockdevIoctlClient* pending_read = nullptr;
    int fifo = -1;  // our end of the node: one byte per queued event (readiness for poll)
    UMockdevIoctlBase* handler = nullptr;

    bool active_low() const {
      return abi == 2 ? (settings.flags & GPIO_V2_LINE_FLAG_ACTIVE_LOW) != 0
                      : (handleflags & GPIOHANDLE_REQUEST_ACTIVE_LOW) != 0;
    }
  };

  // One open fd of the chip: the lines it watches and their changes waiting to be read.
  struct ChipClient {
    std::uint64_t watched = 0;
    std::deque<gpio_v2_line_info_changed> queue;
    UMockdevIoctlClient* pending_read = nullptr;
  };

  GpioChipOptions options;
  SharedTestbed testbed;  // the process's, shared with any other emulated device in it
  UMockdevIoctlBase* chip_handler = nullptr;
  GMainContext* context = nullptr;
  std::string root;
  std::thread glib_thread, script_thread;
  std::atomic<bool> stopping{false};

  mutable std::mutex mutex;  // guards the lines, the chip's clients and the counters
  std::vector<std::unique_ptr<Line>> lines;
  std::map<UMockdevIoctlClient*, ChipClient> chip_clients;
  GpioChipCounters counters;

  std::mutex script_mutex;  // one script at a time
  std::condition_variable script_done, script_stop;
  bool playing = false, stop_script = false;

  std::string chip_node() const { return "/dev/" + options.name; }
  std::string chip_sysfs() const { return "/sys/devices/platform/arkiosk-gpio/" + options.name; }

  static void complete(UMockdevIoctlClient* client, glong result, int error) {
    umockdev_ioctl_client_complete(client, result, error);
  }
  // The client's argument of `size` bytes, or null (and EFAULT answered) when its
  // buffer could not be read.
  template <typename T>
  static T* argument(UMockdevIoctlClient* client) {
    UMockdevIoctlData* d = umockdev_ioctl_data_resolve(umockdev_ioctl_client_get_arg(client), 0, sizeof(T), nullptr);
    if (d == nullptr) complete(client, -1, EFAULT);
    return d == nullptr ? nullptr : reinterpret_cast<T*>(d->data);
  }

  // ---- the chip's ioctls and reads, on the glib thread -------------------------------
  static gboolean on_chip_ioctl(UMockdevIoctlBase*, UMockdevIoctlClient* client, gpointer self) {
    auto* impl = static_cast<Impl*>(self);
    const std::lock_guard lock(impl->mutex);
    const unsigned long request = umockdev_ioctl_client_get_request(client);
    const auto chip_lines = static_cast<unsigned>(impl->lines.size());
    if (request == GPIO_GET_CHIPINFO_IOCTL) {
      auto* info = argument<gpiochip_info>(client);
      if (info == nullptr) return TRUE;
      copy_name(info->name, impl->options.name);
      copy_name(info->label, impl->options.label);
      info->lines = chip_lines;
      complete(client, 0, 0);
    } else if (request == GPIO_GET_LINEINFO_IOCTL) {
      auto* info = argument<gpioline_info>(client);
      if (info == nullptr) return TRUE;
      if (info->line_offset >= chip_lines) return complete(client, -1, EINVAL), TRUE;
      impl->fill_v1_info(*impl->lines[info->line_offset], *info);
      complete(client, 0, 0);
    } else if (request == GPIO_V2_GET_LINEINFO_IOCTL || request == GPIO_V2_GET_LINEINFO_WATCH_IOCTL) {
      auto* info = argument<gpio_v2_line_info>(client);
      if (info == nullptr) return TRUE;
      if (info->offset >= chip_lines || !zero(info->padding)) return complete(client, -1, EINVAL), TRUE;
      if (request == GPIO_V2_GET_LINEINFO_WATCH_IOCTL) {
        std::uint64_t& watched = impl->chip_client(client).watched;
        const std::uint64_t bit = std::uint64_t{1} << info->offset;
        if (watched & bit) return complete(client, -1, EBUSY), TRUE;
        watched |= bit;
      }
      impl->fill_v2_info(*impl->lines[info->offset], *info);
      complete(client, 0, 0);
    } else if (request == GPIO_GET_LINEINFO_UNWATCH_IOCTL) {
      auto* offset = argument<std::uint32_t>(client);
      if (offset == nullptr) return TRUE;
      if (*offset >= chip_lines) return complete(client, -1, EINVAL), TRUE;
      std::uint64_t& watched = impl->chip_client(client).watched;
      const std::uint64_t bit = std::uint64_t{1} << *offset;
      if (!(watched & bit)) return complete(client, -1, EBUSY), TRUE;
      watched &= ~bit;
      complete(client, 0, 0);
    } else if (request == GPIO_GET_LINEEVENT_IOCTL) {
      auto* req = argument<gpioevent_request>(client);
      if (req == nullptr) return TRUE;
      impl->request_v1(client, *req);
    } else if (request == GPIO_V2_GET_LINE_IOCTL) {
      auto* req = argument<gpio_v2_line_request>(client);
      if (req == nullptr) return TRUE;
      impl->request_v2(client, *req);
    } else {
      complete(client, -1, EINVAL);  // the kernel's answer to an ioctl it does not know
    }
    return TRUE;
  }

  // Line-info changes, for a chip fd that watches lines (v2).
  static gboolean on_chip_read(UMockdevIoctlBase*, UMockdevIoctlClient* client, gpointer self) {
    auto* impl = static_cast<Impl*>(self);
    const std::lock_guard lock(impl->mutex);
    ChipClient& c = impl->chip_client(client);
    if (!c.queue.empty()) return impl->complete_chip_read(c, client), TRUE;
    if (c.pending_read != nullptr) return complete(client, -1, EBUSY), TRUE;
    c.pending_read = static_cast<UMockdevIoctlClient*>(g_object_ref(client));
    return TRUE;
  }

  // The chip's clients by their umockdev client, each held (its address stays its own)
  // until it closes. umockdev never emits "client-vanished"; its client's "connected"
  // property turns false when the fd closes.
  ChipClient& chip_client(UMockdevIoctlClient* client) {  // mutex held
    auto [it, added] = chip_clients.try_emplace(client);
    if (added) {
      g_object_ref(client);
      g_signal_connect(client, "notify::connected", G_CALLBACK(on_chip_client_closed), this);
    }
    return it->second;
  }

  static void on_chip_client_closed(GObject* object, GParamSpec*, gpointer self) {
    auto* impl = static_cast<Impl*>(self);
    auto* client = reinterpret_cast<UMockdevIoctlClient*>(object);
    if (umockdev_ioctl_client_get_connected(client)) return;
    const std::lock_guard lock(impl->mutex);
    impl->forget_chip_client(client);
  }

  void forget_chip_client(UMockdevIoctlClient* client) {  // mutex held
    const auto it = chip_clients.find(client);
    if (it == chip_clients.end()) return;
    for (std::size_t i = 0; i < it->second.queue.size(); ++i) drain_byte(chip_fifo_fd);  // its unread changes
    if (it->second.pending_read) g_object_unref(it->second.pending_read);
    chip_clients.erase(it);
    g_signal_handlers_disconnect_by_data(client, this);
    g_object_unref(client);
  }

  void complete_chip_read(ChipClient& c, UMockdevIoctlClient* client) {  // mutex held
    UMockdevIoctlData* arg = umockdev_ioctl_client_get_arg(client);
    const std::size_t size = sizeof(gpio_v2_line_info_changed);
    const std::size_t room = static_cast<std::size_t>(arg->data_len) / size;
    if (room == 0) return complete(client, -1, EINVAL);
    std::size_t n = 0;
    for (; n < room && !c.queue.empty(); ++n) {
      std::memcpy(arg->data + n * size, &c.queue.front(), size);
      c.queue.pop_front();
      drain_byte(chip_fifo_fd);
    }
    complete(client, static_cast<glong>(n * size), 0);
  }

  // A watched line was requested, released or reconfigured: each chip fd that watches
  // it gets the line's info as it is now.
  void line_changed(const Line& line, std::uint32_t what) {  // mutex held
    for (auto& [client, c] : chip_clients) {
      if (!(c.watched & (std::uint64_t{1} << line.offset))) continue;
      gpio_v2_line_info_changed change{};
      fill_v2_info(line, change.info);
      change.timestamp_ns = static_cast<std::uint64_t>(monotonic_ns());
      change.event_type = what;
      c.queue.push_back(change);
      const char one = 1;
      if (::write(chip_fifo_fd, &one, 1) != 1) { /* a full FIFO still leaves it queued */ }
      if (c.pending_read != nullptr) {
        UMockdevIoctlClient* waiting = c.pending_read;
        c.pending_read = nullptr;
        complete_chip_read(c, waiting);
        g_object_unref(waiting);
      }
    }
  }

  void fill_v1_info(const Line& line, gpioline_info& info) const {
    info.flags = line.abi ? GPIOLINE_FLAG_KERNEL : 0;  // "used", as the kernel reports a requested line
    if (line.abi && line.active_low()) info.flags |= GPIOLINE_FLAG_ACTIVE_LOW;
    copy_name(info.name, line.name);
    copy_name(info.consumer, line.abi ? line.consumer : std::string());
  }

  void fill_v2_info(const Line& line, gpio_v2_line_info& info) const {
    std::memset(&info, 0, sizeof info);
    info.offset = line.offset;
    copy_name(info.name, line.name);
    info.flags = GPIO_V2_LINE_FLAG_INPUT;  // buttons: every line is an input
    if (line.abi == 0) return;
    info.flags |= GPIO_V2_LINE_FLAG_USED;
    copy_name(info.consumer, line.consumer);
    if (line.active_low()) info.flags |= GPIO_V2_LINE_FLAG_ACTIVE_LOW;
    if (line.abi == 1) {
      if (line.eventflags & GPIOEVENT_REQUEST_RISING_EDGE) info.flags |= GPIO_V2_LINE_FLAG_EDGE_RISING;
      if (line.eventflags & GPIOEVENT_REQUEST_FALLING_EDGE) info.flags |= GPIO_V2_LINE_FLAG_EDGE_FALLING;
      return;
    }
    info.flags |= line.settings.flags & ~(GPIO_V2_LINE_FLAG_OUTPUT | GPIO_V2_LINE_FLAG_USED);
    if (line.settings.debounce_us != 0) {
      info.num_attrs = 1;
      info.attrs[0].id = GPIO_V2_LINE_ATTR_ID_DEBOUNCE;
      info.attrs[0].debounce_period_us = line.settings.debounce_us;
    }
  }

  // ---- requests ------------------------------------------------------------------------
  // A line already requested may be requested again (the kernel says EBUSY): the
  // emulator cannot see a client close its request fd (notes/hil-umockdev.md), so it
  // takes a new request as the old one's end, and the old fd as stale.
  void release(unsigned offset) {  // mutex held
    Line& line = *lines[offset];
    if (line.abi == 0) return;
    Line& lead = *lines[line.leader];
    for (unsigned m : lead.members) {
      Line& member = *lines[m];
      member.abi = 0;
      member.eventflags = member.handleflags = 0;
      member.settings = {};
      member.consumer.clear();
      line_changed(member, GPIO_V2_LINE_CHANGED_RELEASED);
    }
    lead.members.clear();
    drain(lead);
    if (lead.pending_read != nullptr) {  // a read waiting on the old fd: its request is gone
      complete(lead.pending_read, -1, ENODEV);
      g_object_unref(lead.pending_read);
      lead.pending_read = nullptr;
    }
  }

  // The event fd: the leading line's own emulated node, opened here, in the client's
  // process (which is ours), so that the fd number means the same to it.
  int open_request_fd(Line& lead) {  // mutex held
    const int fd = ::open(lead.node.c_str(), O_RDWR | O_CLOEXEC);
    if (fd >= 0) ++lead.generation;  // its client connects after this: it gets the new one
    return fd;
  }

  void request_v1(UMockdevIoctlClient* client, gpioevent_request& req) {  // mutex held
    if (req.lineoffset >= lines.size() || (req.handleflags & GPIOHANDLE_REQUEST_OUTPUT) ||
        (req.eventflags & ~GPIOEVENT_REQUEST_BOTH_EDGES) != 0 || req.eventflags == 0)
      return complete(client, -1, EINVAL);
    release(req.lineoffset);
    Line& line = *lines[req.lineoffset];
    const int fd = open_request_fd(line);
    if (fd < 0) return complete(client, -1, EIO);
    line.abi = 1;
    line.eventflags = req.eventflags;
    line.handleflags = req.handleflags;
    line.leader = line.offset;
    line.members = {line.offset};
    // Not yet as the kernel, whose v1 queue holds 16 and drops the newest when full: the
    // v1 driver has no larger queue to ask for (docs/gpio.md).
    line.capacity = std::numeric_limits<std::size_t>::max();
    line.consumer.assign(req.consumer_label, strnlen(req.consumer_label, sizeof req.consumer_label));
    req.fd = fd;
    ++counters.requests;
    line_changed(line, GPIO_V2_LINE_CHANGED_REQUESTED);
    complete(client, 0, 0);
  }

  void request_v2(UMockdevIoctlClient* client, gpio_v2_line_request& req) {  // mutex held
    if (const int e = gpio_v2::check_request(req, static_cast<unsigned>(lines.size()))) return complete(client, -1, e);
    const gpio_v2::Parsed parsed = gpio_v2::parse_config(req.config, req.num_lines);
    if (parsed.error) return complete(client, -1, parsed.error);
    if (const int e = gpio_v2::check_distinct(req)) return complete(client, -1, e);
    for (std::uint32_t i = 0; i < req.num_lines; ++i) release(req.offsets[i]);
    Line& lead = *lines[req.offsets[0]];
    const int fd = open_request_fd(lead);
    if (fd < 0) return complete(client, -1, EIO);
    lead.members.assign(req.offsets, req.offsets + req.num_lines);
    lead.seqno = 0;
    lead.capacity = gpio_v2::event_buffer_size(req);
    const std::string consumer(req.consumer, strnlen(req.consumer, sizeof req.consumer));
    for (std::uint32_t i = 0; i < req.num_lines; ++i) {
      Line& line = *lines[req.offsets[i]];
      line.abi = 2;
      line.settings = parsed.lines[i];
      line.leader = lead.offset;
      line.line_seqno = 0;
      line.consumer = consumer;
      line_changed(line, GPIO_V2_LINE_CHANGED_REQUESTED);
    }
    req.fd = fd;
    ++counters.requests;
    complete(client, 0, 0);
  }

  // ---- a request's node: reads give events, ioctls give levels and take a new config ----
  static void on_line_connected(UMockdevIoctlBase*, UMockdevIoctlClient* client, gpointer self) {
    auto* line = static_cast<Line*>(self);
    const std::lock_guard lock(line->impl->mutex);
    g_object_set_data(G_OBJECT(client), "generation", GUINT_TO_POINTER(line->generation));
  }

  // The request this fd was opened for has ended: a newer one took its lines, or the
  // node's line now belongs to a request that another line's node carries.
  static bool stale(const Line& lead, UMockdevIoctlClient* client) {
    const bool leads = lead.abi == 1 || (lead.abi == 2 && lead.leader == lead.offset);
    return !leads || GPOINTER_TO_UINT(g_object_get_data(G_OBJECT(client), "generation")) != lead.generation;
  }

  static gboolean on_line_read(UMockdevIoctlBase*, UMockdevIoctlClient* client, gpointer self) {
    auto* lead = static_cast<Line*>(self);
    const std::lock_guard lock(lead->impl->mutex);
    if (stale(*lead, client)) return complete(client, -1, ENODEV), TRUE;
    if (!lead->queue.empty()) return complete_read(*lead, client), TRUE;
    if (lead->pending_read != nullptr) return complete(client, -1, EBUSY), TRUE;
    lead->pending_read = static_cast<UMockdevIoctlClient*>(g_object_ref(client));
    return TRUE;
  }

  static gboolean on_line_ioctl(UMockdevIoctlBase*, UMockdevIoctlClient* client, gpointer self) {
    auto* lead = static_cast<Line*>(self);
    Impl& impl = *lead->impl;
    const std::lock_guard lock(impl.mutex);
    const unsigned long request = umockdev_ioctl_client_get_request(client);
    if (stale(*lead, client)) return complete(client, -1, ENODEV), TRUE;
    if (lead->abi == 1 && request == GPIOHANDLE_GET_LINE_VALUES_IOCTL) {
      auto* values = argument<gpiohandle_data>(client);
      if (values == nullptr) return TRUE;
      std::memset(values, 0, sizeof *values);
      values->values[0] = static_cast<std::uint8_t>(lead->high != lead->active_low());
      complete(client, 0, 0);
    } else if (lead->abi == 2 && request == GPIO_V2_LINE_GET_VALUES_IOCTL) {
      auto* values = argument<gpio_v2_line_values>(client);
      if (values == nullptr) return TRUE;
      const std::uint64_t lines_mask =
          lead->members.size() >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << lead->members.size()) - 1;
      if ((values->mask & lines_mask) == 0) return complete(client, -1, EINVAL), TRUE;  // none of its lines
      values->bits = 0;
      for (std::size_t i = 0; i < lead->members.size(); ++i) {
        const Line& line = *impl.lines[lead->members[i]];
        if ((values->mask >> i) & 1 && line.high != line.active_low()) values->bits |= std::uint64_t{1} << i;
      }
      complete(client, 0, 0);
    } else if (lead->abi == 2 && request == GPIO_V2_LINE_SET_CONFIG_IOCTL) {
      auto* config = argument<gpio_v2_line_config>(client);
      if (config == nullptr) return TRUE;
      const gpio_v2::Parsed parsed =
          gpio_v2::parse_config(*config, static_cast<unsigned>(lead->members.size()));
      if (parsed.error) return complete(client, -1, parsed.error), TRUE;
      for (std::size_t i = 0; i < lead->members.size(); ++i) {
        Line& line = *impl.lines[lead->members[i]];
        line.settings = parsed.lines[i];
        impl.line_changed(line, GPIO_V2_LINE_CHANGED_CONFIG);
      }
      complete(client, 0, 0);
    } else if (lead->abi == 2 && request == GPIO_V2_LINE_SET_VALUES_IOCTL) {
      complete(client, -1, EPERM);  // inputs: the kernel refuses to set them
    } else {
      complete(client, -1, EINVAL);  // the kernel's answer to an ioctl it does not know
    }
    return TRUE;
  }

  // Hands the client as many whole queued events as its buffer holds (the kernel wants
  // room for at least one).
  static void complete_read(Line& lead, UMockdevIoctlClient* client) {  // mutex held
    UMockdevIoctlData* arg = umockdev_ioctl_client_get_arg(client);
    const std::size_t size = lead.queue.front().size;
    const std::size_t room = static_cast<std::size_t>(arg->data_len) / size;
    if (room == 0) return complete(client, -1, EINVAL);
    std::size_t n = 0;
    for (; n < room && !lead.queue.empty(); ++n) {
      std::memcpy(arg->data + n * size, lead.queue.front().bytes.data(), size);
      lead.queue.pop_front();
      drain_byte(lead.fifo);
    }
    complete(client, static_cast<glong>(n * size), 0);
  }

  static void drain_byte(int fifo) {
    char byte;
    if (::read(fifo, &byte, 1) != 1) { /* the byte of a drained event */ }
  }

  void drain(Line& lead) {  // mutex held: a new request starts with no events
    while (!lead.queue.empty()) {
      lead.queue.pop_front();
      drain_byte(lead.fifo);
    }
  }

  // The event as the line's request reports it: v1's gpioevent_data, or v2's
  // gpio_v2_line_event with the request's and the line's sequence numbers.
  Event make_event(Line& line, Line& lead, bool rising, TimeNs t_ns) {  // mutex held
    Event ev;
    if (line.abi == 1) {
      gpioevent_data v1{};
      v1.timestamp = static_cast<std::uint64_t>(t_ns);  // CLOCK_MONOTONIC: the kernel's v1 clock since 5.7
      v1.id = rising ? GPIOEVENT_EVENT_RISING_EDGE : GPIOEVENT_EVENT_FALLING_EDGE;
      std::memcpy(ev.bytes.data(), &v1, sizeof v1);
      ev.size = sizeof v1;
      return ev;
    }
    gpio_v2_line_event v2{};
    const bool realtime = line.settings.flags & GPIO_V2_LINE_FLAG_EVENT_CLOCK_REALTIME;
    v2.timestamp_ns = static_cast<std::uint64_t>(realtime ? t_ns + (wall_clock_ns() - monotonic_ns()) : t_ns);
    v2.id = rising ? GPIO_V2_LINE_EVENT_RISING_EDGE : GPIO_V2_LINE_EVENT_FALLING_EDGE;
    v2.offset = line.offset;
    v2.seqno = ++lead.seqno;
    v2.line_seqno = ++line.line_seqno;
    std::memcpy(ev.bytes.data(), &v2, sizeof v2);
    ev.size = sizeof v2;
    return ev;
  }

  // `t_ns`: the event's stamp, the time the level changed (a script's own time, so that
  // a late-running script thread does not move its edges).
  void set_level(unsigned offset, bool high, TimeNs t_ns) {
    const std::lock_guard lock(mutex);
    if (const auto lead = queue_edge(offset, high, t_ns)) wake_reader(*lead);
  }

  // A level change and its event, if the line's request wants one; the request's
  // leader line, whose reader to wake, when there is an event. Mutex held.
  std::optional<unsigned> queue_edge(unsigned offset, bool high, TimeNs t_ns) {
    if (offset >= lines.size()) return std::nullopt;
    Line& line = *lines[offset];
    if (line.high == high) return std::nullopt;
    line.high = high;
    ++counters.edges;
    if (line.abi == 0) return std::nullopt;
    const bool rising = high != line.active_low();  // as the requester sees the line
    const bool wanted = line.abi == 1
        ? (line.eventflags & (rising ? GPIOEVENT_REQUEST_RISING_EDGE : GPIOEVENT_REQUEST_FALLING_EDGE)) != 0
        : (line.settings.flags & (rising ? GPIO_V2_LINE_FLAG_EDGE_RISING : GPIO_V2_LINE_FLAG_EDGE_FALLING)) != 0;
    if (!wanted) return std::nullopt;
    Line& lead = *lines[line.leader];
    if (lead.queue.size() >= lead.capacity) {  // full: the kernel drops the oldest
      lead.queue.pop_front();
      drain_byte(lead.fifo);
      ++counters.events_dropped;
    }
    lead.queue.push_back(make_event(line, lead, rising, t_ns));
    ++counters.events_queued;
    const char one = 1;
    if (::write(lead.fifo, &one, 1) != 1) { /* a full FIFO still leaves the event queued */ }
    return line.leader;
  }

  void wake_reader(unsigned leader) {  // mutex held: a read waiting on an empty queue gets its events
    Line& lead = *lines[leader];
    if (lead.pending_read != nullptr && !lead.queue.empty()) {
      UMockdevIoctlClient* client = lead.pending_read;
      lead.pending_read = nullptr;
      complete_read(lead, client);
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

  // Each burst of edges (closer than 1 ms) is queued whole, under the chip's lock, when
  // its last edge is due. A kernel's edge is readable as soon as it is stamped; a script
  // thread that woke late in the middle of a bounce would hand the driver half a burst
  // stamped in the past, and the rest only after the driver had judged the level stable.
  // Whole, a late burst is what a slow reader finds queued, which the driver handles.
  void play(std::vector<ScriptedPress> presses) {
    const std::vector<ScriptedEdge> edges = press_edges(presses, monotonic_ns(), options.idle_high);
    constexpr TimeNs kBurstGap = 1'000'000;
    for (std::size_t first = 0; first < edges.size();) {
      std::size_t last = first;
      while (last + 1 < edges.size() && edges[last + 1].t - edges[last].t < kBurstGap) ++last;
      const TimeNs wait = edges[last].t - monotonic_ns();
      if (wait > 0) {
        std::unique_lock lock(script_mutex);
        if (script_stop.wait_for(lock, std::chrono::nanoseconds(wait), [&] { return stop_script; })) break;
      }
      {
        const std::lock_guard lock(mutex);
        std::vector<unsigned> leaders;
        for (std::size_t k = first; k <= last; ++k)
          if (const auto lead = queue_edge(edges[k].line, edges[k].high, edges[k].t)) leaders.push_back(*lead);
        for (unsigned lead : leaders) wake_reader(lead);
      }
      first = last + 1;
    }
  }
};

std::vector<ScriptedEdge> press_edges(const std::vector<ScriptedPress>& presses, TimeNs start, bool idle_high) {
  std::vector<ScriptedEdge> edges;
  const bool pressed_level = !idle_high;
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
  std::stable_sort(edges.begin(), edges.end(), [](const ScriptedEdge& a, const ScriptedEdge& b) { return a.t < b.t; });
  return edges;
}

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
    g_signal_connect(raw->chip_handler, "handle-read", G_CALLBACK(Impl::on_chip_read), raw);
    Status ok = raw->testbed.attach_ioctl(raw->chip_node(), raw->chip_handler);
    for (auto& line : raw->lines) {
      line->handler = umockdev_ioctl_base_new();
      g_signal_connect(line->handler, "handle-ioctl", G_CALLBACK(Impl::on_line_ioctl), line.get());
      g_signal_connect(line->handler, "handle-read", G_CALLBACK(Impl::on_line_read), line.get());
      g_signal_connect(line->handler, "client-connected", G_CALLBACK(Impl::on_line_connected), line.get());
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
    for (auto& [client, c] : impl_->chip_clients) {
      if (c.pending_read) {
        umockdev_ioctl_client_complete(c.pending_read, -1, ENODEV);
        g_object_unref(c.pending_read);
        c.pending_read = nullptr;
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
  for (auto& [client, c] : impl_->chip_clients) {  // fds still open: let their clients go
    g_signal_handlers_disconnect_by_data(client, impl_.get());
    g_object_unref(client);
  }
  impl_->chip_clients.clear();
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
