// arkiosk-usbip: plugs emulated USB devices into the kernel's own USB stack through
// vhci_hcd (USB/IP over a socket pair, no network), for the VM stage (hil/vm). Runs in
// the guest, as root:
//
//   arkiosk-usbip tracker [--fault stall|malformed|broken-descriptor] [--control FIFO]
//
// It prints one JSON object per line on stdout (attached, detached, stopped with the
// counters) and takes commands, one per line, from the control FIFO: unplug, replug,
// quit. SIGTERM or SIGINT detaches and stops it too.
#include <fcntl.h>
#include <poll.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <fstream>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "arkiosk/core/time.hpp"
#include "arkiosk/hil/motions.hpp"
#include "arkiosk/hil/trajectory.hpp"
#include "arkiosk/hil_usbip/usb_tracker.hpp"

namespace {

std::atomic<int> stop_signal{0};
extern "C" void on_stop_signal(int sig) { stop_signal = sig; }

// One line on stdout in one write(2): a test reads these as they come.
void emit(nlohmann::json event) {
  event["t_ns"] = arkiosk::monotonic_ns();
  const std::string line = event.dump() + "\n";
  [[maybe_unused]] const ssize_t n = ::write(STDOUT_FILENO, line.data(), line.size());
}

void say(const std::string& text) {
  const std::string line = "arkiosk-usbip: " + text + "\n";
  [[maybe_unused]] const ssize_t n = ::write(STDERR_FILENO, line.data(), line.size());
}

// Reads the control FIFO's lines; opened read-write so it never sees end-of-file
// when a writer closes it.
class ControlFifo {
 public:
  explicit ControlFifo(const std::string& path) {
    if (path.empty()) return;
    fd_ = ::open(path.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
  }
  ~ControlFifo() {
    if (fd_ >= 0) ::close(fd_);
  }
  bool ok() const { return fd_ >= 0; }
  // The next command, waiting up to timeout_ms; empty if none came.
  std::string next(int timeout_ms) {
    for (;;) {
      const auto newline = buffer_.find('\n');
      if (newline != std::string::npos) {
        std::string line = buffer_.substr(0, newline);
        buffer_.erase(0, newline + 1);
        return line;
      }
      if (fd_ < 0) {
        ::poll(nullptr, 0, timeout_ms);
        return {};
      }
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, timeout_ms) <= 0) return {};
      char chunk[256];
      const ssize_t n = ::read(fd_, chunk, sizeof chunk);
      if (n <= 0) return {};
      buffer_.append(chunk, std::size_t(n));
      timeout_ms = 0;
    }
  }

 private:
  int fd_ = -1;
  std::string buffer_;
};

}  // namespace

int main(int argc, char** argv) {
  namespace usbip = arkiosk::hil::usbip;
  CLI::App app{"plugs emulated USB devices into the kernel's USB stack through vhci_hcd (USB/IP)"};
  app.require_subcommand(1);
  auto* tracker = app.add_subcommand("tracker", "the 6D tracker: the firmware core behind its USB HID descriptors");
  usbip::UsbTrackerOptions options;
  std::string fault = "none", control_path, trajectory_file, vhci = "/sys/devices/platform/vhci_hcd.0";
  double seconds = 0;
  tracker->add_option("--serial", options.serial, "the serial number (up to 16 characters)");
  tracker->add_option("--rate", options.rate_hz, "the report rate at power-on, Hz")->check(CLI::Range(1, 1000));
  tracker->add_option("--fault", fault, "a faulty device: stall (its endpoint, after 500 reports), malformed (its "
                                        "reports, after 500), broken-descriptor (its HID report descriptor)")
      ->check(CLI::IsMember({"none", "stall", "malformed", "broken-descriptor"}));
  tracker->add_option("--trajectory", trajectory_file, "scripted motion (hil/trajectories/*.json); default: the pivot demo")
      ->check(CLI::ExistingFile);
  tracker->add_option("--control", control_path, "a FIFO to read commands from: unplug, replug, quit")
      ->check(CLI::ExistingFile);
  tracker->add_option("--seconds", seconds, "stop after this long (0: at quit or a signal)")->check(CLI::NonNegativeNumber);
  tracker->add_option("--vhci", vhci, "vhci_hcd's sysfs folder");
  std::string refused_log;
  tracker->add_option("--refused-log", refused_log,
                      "at the end, write the sequence numbers the firmware refused, one a line (the host had no "
                      "IN transfer queued for them)");
  CLI11_PARSE(app, argc, argv);

  if (fault == "stall") options.fault = usbip::TrackerFault::stall;
  if (fault == "malformed") options.fault = usbip::TrackerFault::malformed;
  if (fault == "broken-descriptor") options.fault = usbip::TrackerFault::broken_descriptor;
  if (options.serial.size() > AKT_SERIAL_LENGTH) {
    say("--serial '" + options.serial + "' is longer than " + std::to_string(AKT_SERIAL_LENGTH) + " characters");
    return 2;
  }
  std::function<arkiosk::hil::ReceiverPoses(double)> poses = arkiosk::hil::pivot_demo;
  if (!trajectory_file.empty()) {
    auto trajectory = arkiosk::hil::load_trajectory(trajectory_file);
    if (!trajectory) {
      say(trajectory.error().message);
      return 2;
    }
    poses = [t = *trajectory](double s) { return t.at(s); };
  }
  ControlFifo control(control_path);
  if (!control_path.empty() && !control.ok()) {
    say("cannot open the control FIFO " + control_path);
    return 2;
  }
  std::signal(SIGTERM, on_stop_signal);
  std::signal(SIGINT, on_stop_signal);

  usbip::UsbTracker device(arkiosk::hil::motion_from(poses), options);
  std::unique_ptr<usbip::Server> server;
  auto plug = [&]() -> bool {
    device.power_cycle();  // before the attach: the kernel's first requests meet the fresh device
    auto attached = usbip::Server::attach(device, {vhci, -1});
    if (!attached) {
      say(attached.error().message);
      emit({{"event", "error"}, {"message", attached.error().message}});
      return false;
    }
    server = std::move(*attached);
    device.power_on(*server);
    emit({{"event", "attached"}, {"device", "tracker"}, {"port", server->port()}, {"serial", options.serial},
          {"clock_origin_ns", device.clock_origin_ns()}});
    return true;
  };
  auto unplug = [&](const std::string& why) {
    if (!server) return;
    device.power_off();
    const int port = server->port();
    server->detach();
    emit({{"event", "detached"}, {"device", "tracker"}, {"port", port}, {"why", why}});
    server.reset();
  };
  if (!plug()) return 1;

  const auto start = std::chrono::steady_clock::now();
  int status = 0;
  while (stop_signal == 0) {
    if (seconds > 0 && std::chrono::steady_clock::now() - start >= std::chrono::duration<double>(seconds)) break;
    const std::string command = control.next(50);
    if (command == "quit") break;
    if (command == "unplug") {
      unplug("unplug");
    } else if (command == "replug") {
      unplug("replug");
      if (!plug()) {
        status = 1;
        break;
      }
    } else if (!command.empty()) {
      say("unknown command '" + command + "' (unplug, replug, quit)");
    }
    if (server && !server->connected()) {  // the kernel dropped it: say so once
      emit({{"event", "dropped"}, {"device", "tracker"}, {"why", server->end_reason()}});
      device.power_off();
      server.reset();
    }
  }
  const auto c = device.counters();
  const auto refused = device.refused_sequences();
  unplug("stop");
  if (!refused_log.empty()) {
    std::ofstream out(refused_log);
    for (const std::uint16_t sequence : refused) out << sequence << "\n";
    if (!out.flush()) {
      say("cannot write " + refused_log);
      status = 1;
    }
  }
  emit({{"event", "stopped"},
        {"reports_sent", c.reports_sent},
        {"reports_missed", c.reports_missed},
        {"sends_refused", c.sends_refused},
        {"delivered", c.delivered}});
  return status;
}
