#include "arkiosk/hil/tracker_emulator.hpp"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <deque>
#include <future>
#include <linux/hidraw.h>
#include <mutex>
#include <sys/ioctl.h>
#include <thread>
#include <unistd.h>
#include <vector>

#include <umockdev.h>

#include "arkiosk/firmware_host/host_port.h"
#include "arkiosk/hil_umockdev/testbed.hpp"
#include "arkiosk/protocol/tracker.h"

namespace arkiosk::hil {
namespace {

constexpr const char* kUsbDevice = "/sys/devices/arkiosk-usb/1-1";

std::string hex(const std::uint8_t* bytes, std::size_t n) {
  static const char* digits = "0123456789ABCDEF";
  std::string out;
  for (std::size_t i = 0; i < n; ++i) {
    out += digits[bytes[i] >> 4];
    out += digits[bytes[i] & 15];
  }
  return out;
}

// The sysfs of a USB HID device as hidapi's hidraw backend walks it (notes/hil-umockdev.md).
std::string device_tree(const std::string& serial) {
  std::size_t n = 0;
  const std::uint8_t* descriptor = akt_report_descriptor(&n);
  const std::string usb = "/devices/arkiosk-usb/1-1";
  const std::string intf = usb + "/1-1:1.0";
  const std::string hid = intf + "/0003:1209:000A.0001";
  return "P: " + usb +
         "\nE: SUBSYSTEM=usb\nE: DEVTYPE=usb_device\nA: manufacturer=arkiosk\n"
         "A: product=arkiosk 6D tracker\nA: bcdDevice=0100\nA: idVendor=1209\n"
         "A: idProduct=000a\nA: serial=" + serial + "\n\n"
         "P: " + intf + "\nE: SUBSYSTEM=usb\nE: DEVTYPE=usb_interface\nA: bInterfaceNumber=00\n\n"
         "P: " + hid + "\nE: SUBSYSTEM=hid\nE: HID_ID=0003:00001209:0000000A\n"
         "E: HID_NAME=arkiosk 6D tracker\nE: HID_UNIQ=" + serial +
         "\nH: report_descriptor=" + hex(descriptor, n) + "\n\n"
         "P: " + hid + "/hidraw/hidraw0\nE: SUBSYSTEM=hidraw\nE: DEVNAME=/dev/hidraw0\n"
         "A: dev=243:0\nL: device=../../../0003:1209:000A.0001\n";
}

}  // namespace

struct TrackerEmulator::Impl {
  Motion motion;
  EmulatorOptions options;
  SharedTestbed testbed;  // the process's, shared with any other emulated device in it
  UMockdevIoctlBase* handler = nullptr;
  GMainContext* context = nullptr;
  std::string root;
  std::thread glib_thread, device_thread;
  std::atomic<bool> stopping{false};

  mutable std::mutex mutex;  // guards everything below
  akt_host_clock clock{};
  akt_tracker firmware{};
  bool plugged = true;
  unsigned generation = 1;     // bumped by each replug; stale clients get ENODEV
  bool client_open = false;
  std::deque<std::vector<std::uint8_t>> queue;
  UMockdevIoctlClient* pending_read = nullptr;
  int fifo = -1;               // our end of the node: one byte per queued report
  unsigned drop = 0, corrupt = 0, truncate = 0;
  EmulatorCounters counters;

  // ---- the firmware's HAL --------------------------------------------------
  // The core's clock. The emulator runs the core on a virtual clock that it advances
  // slot by slot (see run_device), and samples the motion at that same instant, so
  // every report's timestamp is exact.
  std::uint32_t virtual_now_us = 0;
  static std::uint32_t hal_now(void* self) { return static_cast<Impl*>(self)->virtual_now_us; }
  static void hal_sensors(void* self, akt_receiver_sample* samples, std::uint8_t* buttons) {
    auto* impl = static_cast<Impl*>(self);
    *buttons = 0;
    impl->motion(impl->virtual_now_us * 1e-6, samples, buttons);
  }
  static bool hal_send(void* self, const std::uint8_t* report, std::size_t length) {
    static_cast<Impl*>(self)->on_report(report, length);
    return true;  // the USB link accepted it; losses happen "in transit" below
  }

  void power_on() {  // called with the mutex held
    akt_host_clock_init(&clock, options.drift_ppm);
    virtual_now_us = akt_host_now_us(&clock);
    const akt_hal hal{this, hal_now, hal_sensors, hal_send};
    akt_tracker_init(&firmware, &hal, options.serial.c_str(), options.rate_hz);
  }

  void on_report(const std::uint8_t* report, std::size_t length) {  // mutex held
    if (!plugged || !client_open) return;  // nobody listens: the kernel discards it
    ++counters.generated;
    if (drop > 0) {
      --drop;
      ++counters.dropped;
      return;
    }
    // One fault per report, in this order: dropped, then truncated, then corrupted.
    std::vector<std::uint8_t> bytes(report, report + length);
    if (truncate > 0) {
      --truncate;
      bytes.resize(40);
    } else if (corrupt > 0) {
      --corrupt;
      ++counters.corrupted;
      bytes[20] ^= 0x04;  // one bit inside receiver 0's block
    }
    if (pending_read != nullptr) {
      complete_read(pending_read, bytes);
      pending_read = nullptr;
      return;
    }
    if (queue.size() >= options.queue_reports) {
      ++counters.overflowed;
      return;
    }
    queue.push_back(std::move(bytes));
    const char one = 1;
    if (::write(fifo, &one, 1) != 1) { /* a full FIFO still leaves the report queued */ }
  }

  void complete_read(UMockdevIoctlClient* client, const std::vector<std::uint8_t>& bytes) {
    UMockdevIoctlData* arg = umockdev_ioctl_client_get_arg(client);
    const std::size_t n = std::min<std::size_t>(bytes.size(), std::size_t(arg->data_len));
    std::memcpy(arg->data, bytes.data(), n);
    ++counters.delivered;
    umockdev_ioctl_client_complete(client, static_cast<glong>(n), 0);
    g_object_unref(client);
  }

  // Fails a read that is waiting for a report: the device is gone.
  void fail_pending_read() {  // mutex held
    if (pending_read == nullptr) return;
    umockdev_ioctl_client_complete(pending_read, -1, ENODEV);
    g_object_unref(pending_read);
    pending_read = nullptr;
  }

  void drain_fifo_byte() {
    char byte;
    if (::read(fifo, &byte, 1) != 1) { /* nothing to drain */ }
  }

  bool stale(UMockdevIoctlClient* client) const {
    return !plugged || GPOINTER_TO_UINT(g_object_get_data(G_OBJECT(client), "generation")) !=
                           generation;
  }

  // ---- umockdev callbacks, on the glib thread ---------------------------------
  static void on_connected(UMockdevIoctlBase*, UMockdevIoctlClient* client, gpointer self) {
    auto* impl = static_cast<Impl*>(self);
    const std::lock_guard lock(impl->mutex);
    g_object_set_data(G_OBJECT(client), "generation", GUINT_TO_POINTER(impl->generation));
    // The kernel empties a hidraw queue when it is opened.
    while (!impl->queue.empty()) {
      impl->queue.pop_front();
      impl->drain_fifo_byte();
    }
    impl->client_open = true;
  }

  static gboolean on_read(UMockdevIoctlBase*, UMockdevIoctlClient* client, gpointer self) {
    auto* impl = static_cast<Impl*>(self);
    const std::lock_guard lock(impl->mutex);
    if (impl->stale(client)) {
      umockdev_ioctl_client_complete(client, -1, ENODEV);
      return TRUE;
    }
    if (!impl->queue.empty()) {
      std::vector<std::uint8_t> bytes = std::move(impl->queue.front());
      impl->queue.pop_front();
      impl->drain_fifo_byte();
      g_object_ref(client);
      impl->complete_read(client, bytes);
      return TRUE;
    }
    if (impl->pending_read != nullptr) {  // one reader at a time, as hidapi reads
      umockdev_ioctl_client_complete(client, -1, EBUSY);
      return TRUE;
    }
    impl->pending_read = static_cast<UMockdevIoctlClient*>(g_object_ref(client));
    return TRUE;
  }

  static gboolean on_ioctl(UMockdevIoctlBase*, UMockdevIoctlClient* client, gpointer self) {
    auto* impl = static_cast<Impl*>(self);
    const std::lock_guard lock(impl->mutex);
    const unsigned long request = umockdev_ioctl_client_get_request(client);
    UMockdevIoctlData* arg = umockdev_ioctl_client_get_arg(client);
    if (impl->stale(client)) {
      umockdev_ioctl_client_complete(client, -1, ENODEV);
      return TRUE;
    }
    std::size_t descriptor_size = 0;
    const std::uint8_t* descriptor = akt_report_descriptor(&descriptor_size);
    if (request == HIDIOCGRDESCSIZE) {
      UMockdevIoctlData* d = umockdev_ioctl_data_resolve(arg, 0, sizeof(int), nullptr);
      const int size = static_cast<int>(descriptor_size);
      std::memcpy(d->data, &size, sizeof size);
      umockdev_ioctl_client_complete(client, 0, 0);
    } else if (request == HIDIOCGRDESC) {
      UMockdevIoctlData* d =
          umockdev_ioctl_data_resolve(arg, 0, sizeof(hidraw_report_descriptor), nullptr);
      auto* out = reinterpret_cast<hidraw_report_descriptor*>(d->data);
      out->size = static_cast<std::uint32_t>(descriptor_size);
      std::memcpy(out->value, descriptor, descriptor_size);
      umockdev_ioctl_client_complete(client, 0, 0);
    } else if (_IOC_TYPE(request) == 'H' && (_IOC_NR(request) == 6 || _IOC_NR(request) == 7)) {
      const std::size_t length = _IOC_SIZE(request);
      UMockdevIoctlData* d = umockdev_ioctl_data_resolve(arg, 0, length, nullptr);
      int result = 0;
      if (_IOC_NR(request) == 7) {  // HIDIOCGFEATURE: d->data[0] holds the report ID
        result = akt_tracker_get_feature(&impl->firmware, d->data[0], d->data, length);
        if (result > 0 && d->data[0] == AKT_REPORT_INFO)
          akt_put_u16(d->data + AKT_INFO_OFF_PROTOCOL, impl->options.protocol_version);
      } else {                      // HIDIOCSFEATURE
        result = akt_tracker_set_feature(&impl->firmware, d->data, length);
        if (result == AKT_OK) result = static_cast<int>(length);
      }
      // A refused feature request is a STALL on the control pipe: the kernel says EPIPE.
      if (result < 0) {
        umockdev_ioctl_client_complete(client, -1, EPIPE);
      } else {
        umockdev_ioctl_client_complete(client, result, 0);
      }
    } else {
      umockdev_ioctl_client_complete(client, -1, ENOTTY);
    }
    return TRUE;
  }

  static void on_vanished(UMockdevIoctlBase*, UMockdevIoctlClient* client, gpointer self) {
    auto* impl = static_cast<Impl*>(self);
    const std::lock_guard lock(impl->mutex);
    if (impl->pending_read == client) {
      g_object_unref(impl->pending_read);
      impl->pending_read = nullptr;
    }
    impl->client_open = false;
  }

  Status add_device() {  // mutex held
    if (auto added = testbed.add_from_string(device_tree(options.serial)); !added)
      return fail(Errc::device, "emulated tracker: cannot build its sysfs: " + added.error().message);
    auto node = testbed.make_fifo_node("/dev/hidraw0");
    if (!node) {
      testbed.remove_device(kUsbDevice);
      return fail(node.error().code, "emulated tracker: " + node.error().message);
    }
    fifo = *node;
    return {};
  }

  // The device leaves the testbed with its children, /dev/hidraw0 and their links; the
  // other devices in it (an emulated GPIO chip) stay.
  void remove_device() {  // mutex held
    testbed.remove_device(kUsbDevice);
    if (fifo >= 0) {
      const char one = 1;  // wake a client blocked in poll(), so its read sees ENODEV
      if (::write(fifo, &one, 1) != 1) { /* nothing to wake */ }
      ::close(fifo);
      fifo = -1;
    }
  }

  // The device's main loop. A microcontroller is never late for a report slot, but
  // this thread can be (the host may not schedule it for several milliseconds). So it
  // runs the core on a virtual clock: each wake-up polls the core at every slot that
  // has come due, at that slot's own time. After a host stall the reports then arrive
  // in a burst, as a real device's would sit in the kernel's queue, instead of missing.
  void run_device() {
    while (!stopping) {
      std::int32_t wait_us = 1000;
      {
        const std::lock_guard lock(mutex);
        if (plugged) {
          const std::uint32_t real_us = akt_host_now_us(&clock);
          if (!firmware.scheduled) {  // just powered on, or the rate changed
            virtual_now_us = real_us;
            akt_tracker_poll(&firmware);
          }
          for (int slot = 0; slot < 256 && static_cast<std::int32_t>(real_us -
                                                                      firmware.next_due_us) >= 0;
               ++slot) {
            virtual_now_us = firmware.next_due_us;
            akt_tracker_poll(&firmware);
          }
          wait_us = static_cast<std::int32_t>(firmware.next_due_us - real_us);
        }
      }
      wait_us = std::clamp(wait_us, 0, 1000);
      if (wait_us > 0) std::this_thread::sleep_for(std::chrono::microseconds(wait_us));
    }
  }
};

Result<std::unique_ptr<TrackerEmulator>> TrackerEmulator::start(Motion motion,
                                                                EmulatorOptions options) {
  auto impl = std::make_unique<Impl>();
  impl->motion = std::move(motion);
  impl->options = std::move(options);
  // Serving another process (arkiosk-emulate), this one runs without the preload.
  if (impl->options.in_process) {
    if (auto preload = impl->testbed.require_preload("the emulated tracker"); !preload)
      return tl::unexpected(preload.error());
  }
  impl->root = impl->testbed.root_dir();

  // umockdev answers ioctls in the main context that was the thread's default when the
  // handler was attached, so attach and iterate on a thread of our own.
  impl->context = g_main_context_new();
  std::promise<Status> attached;
  Impl* raw = impl.get();
  impl->glib_thread = std::thread([raw, &attached] {
    g_main_context_push_thread_default(raw->context);
    raw->handler = umockdev_ioctl_base_new();
    g_signal_connect(raw->handler, "handle-ioctl", G_CALLBACK(Impl::on_ioctl), raw);
    g_signal_connect(raw->handler, "handle-read", G_CALLBACK(Impl::on_read), raw);
    g_signal_connect(raw->handler, "client-connected", G_CALLBACK(Impl::on_connected), raw);
    g_signal_connect(raw->handler, "client-vanished", G_CALLBACK(Impl::on_vanished), raw);
    attached.set_value(raw->testbed.attach_ioctl("/dev/hidraw0", raw->handler));
    while (!raw->stopping) g_main_context_iteration(raw->context, TRUE);
    g_main_context_pop_thread_default(raw->context);
  });
  Status ok = attached.get_future().get();
  if (ok) {
    const std::lock_guard lock(impl->mutex);
    ok = impl->add_device();
    if (ok) impl->power_on();
  }
  if (!ok) {
    impl->plugged = false;  // nothing of it is in the testbed
    std::unique_ptr<TrackerEmulator> cleanup(new TrackerEmulator(std::move(impl)));
    return fail(ok.error().code, "emulated tracker: " + ok.error().message);
  }
  impl->device_thread = std::thread([raw] { raw->run_device(); });
  return std::unique_ptr<TrackerEmulator>(new TrackerEmulator(std::move(impl)));
}

TrackerEmulator::TrackerEmulator(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

TrackerEmulator::~TrackerEmulator() {
  impl_->stopping = true;
  if (impl_->device_thread.joinable()) impl_->device_thread.join();
  g_main_context_wakeup(impl_->context);
  impl_->glib_thread.join();
  {
    // The testbed may outlive this emulator (another emulated device still uses it):
    // take the device out of it.
    const std::lock_guard lock(impl_->mutex);
    impl_->fail_pending_read();
    if (impl_->plugged) impl_->remove_device();
    if (impl_->fifo >= 0) ::close(impl_->fifo);
  }
  impl_->testbed.detach_ioctl("/dev/hidraw0");
  g_object_unref(impl_->handler);
  g_main_context_unref(impl_->context);
}

void TrackerEmulator::unplug() {
  const std::lock_guard lock(impl_->mutex);
  if (!impl_->plugged) return;
  impl_->plugged = false;
  impl_->queue.clear();
  impl_->fail_pending_read();
  impl_->remove_device();
}

void TrackerEmulator::replug() {
  const std::lock_guard lock(impl_->mutex);
  if (impl_->plugged) return;
  ++impl_->generation;
  impl_->client_open = false;
  if (impl_->add_device()) {
    impl_->plugged = true;
    impl_->power_on();
  }
}

void TrackerEmulator::drop_next(unsigned n) {
  const std::lock_guard lock(impl_->mutex);
  impl_->drop += n;
}
void TrackerEmulator::corrupt_next(unsigned n) {
  const std::lock_guard lock(impl_->mutex);
  impl_->corrupt += n;
}
void TrackerEmulator::truncate_next(unsigned n) {
  const std::lock_guard lock(impl_->mutex);
  impl_->truncate += n;
}

EmulatorCounters TrackerEmulator::counters() const {
  const std::lock_guard lock(impl_->mutex);
  EmulatorCounters c = impl_->counters;
  c.missed_slots = impl_->firmware.counters.reports_missed;
  return c;
}

std::string TrackerEmulator::root_dir() const { return impl_->root; }

std::int64_t TrackerEmulator::clock_origin_ns() const {
  const std::lock_guard lock(impl_->mutex);
  return impl_->clock.origin_ns;
}

}  // namespace arkiosk::hil
