// arkiosk-usbip: plugs emulated USB devices into the kernel's own USB stack through
// vhci_hcd (USB/IP over a socket pair, no network), for the VM stage (hil/vm). Runs in
// the guest, as root:
//
//   arkiosk-usbip tracker [--fault stall|malformed|broken-descriptor] [--control FIFO]
//   arkiosk-usbip buttons [--control FIFO]   (a CP2112 with the four buttons on GPIO.0-3)
//   arkiosk-usbip camera --image PNG [--save DIR] [--control FIFO]   (a UVC 1.1 webcam)
//
// It prints one JSON object per line on stdout (attached, detached, stopped with the
// counters; for the buttons each press as it was made, for the camera with --save the
// first frame of each format and size it streamed) and takes commands, one per
// line, from the control FIFO: unplug, replug, quit, and for the buttons
// `press BUTTON HOLD_MS [BOUNCE_MS]`, `hold BUTTON`, `release BUTTON`. SIGTERM or SIGINT
// detaches and stops it too.
#include <fcntl.h>
#include <poll.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <fstream>
#include <functional>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "arkiosk/core/time.hpp"
#include "arkiosk/hil/motions.hpp"
#include "arkiosk/hil/trajectory.hpp"
#include "arkiosk/hil_gpio/gpio_chip_emulator.hpp"  // press_edges
#include "arkiosk/hil_usbip/usb_cp2112.hpp"
#include "arkiosk/hil_usbip/usb_tracker.hpp"
#include "arkiosk/hil_usbip/usb_uvc_camera.hpp"
#include "arkiosk/hil_usbip/webcam_pictures.hpp"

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

// The control FIFO opened (if one is given; false, said, if it cannot be), and SIGTERM
// and SIGINT set to stop the device's loop.
bool ready_to_serve(const ControlFifo& control, const std::string& path) {
  if (!path.empty() && !control.ok()) {
    say("cannot open the control FIFO " + path);
    return false;
  }
  std::signal(SIGTERM, on_stop_signal);
  std::signal(SIGINT, on_stop_signal);
  return true;
}

// One emulated device on a vhci_hcd port, and the events a test reads about it.
// The hooks let a device with a life of its own (the tracker's firmware loop) start
// and stop with the connection.
class Plug {
 public:
  struct Hooks {
    std::function<void()> before_attach = [] {};
    std::function<void(arkiosk::hil::usbip::Server&)> after_attach = [](arkiosk::hil::usbip::Server&) {};
    std::function<void()> before_detach = [] {};
    std::function<nlohmann::json()> attached_fields = [] { return nlohmann::json::object(); };
  };
  Plug(arkiosk::hil::usbip::UsbDevice& device, std::string name, std::string vhci, Hooks hooks)
      : device_(device), name_(std::move(name)), vhci_(std::move(vhci)), hooks_(std::move(hooks)) {}
  bool plug() {
    hooks_.before_attach();
    auto attached = arkiosk::hil::usbip::Server::attach(device_, {vhci_, -1});
    if (!attached) {
      say(attached.error().message);
      emit({{"event", "error"}, {"message", attached.error().message}});
      return false;
    }
    server_ = std::move(*attached);
    hooks_.after_attach(*server_);
    nlohmann::json event = hooks_.attached_fields();
    event.update({{"event", "attached"}, {"device", name_}, {"port", server_->port()}});
    emit(std::move(event));
    return true;
  }
  void unplug(const std::string& why) {
    if (!server_) return;
    hooks_.before_detach();
    const int port = server_->port();
    server_->detach();
    emit({{"event", "detached"}, {"device", name_}, {"port", port}, {"why", why}});
    server_.reset();
  }
  // The kernel dropped the connection: say so once.
  void notice_drop() {
    if (!server_ || server_->connected()) return;
    emit({{"event", "dropped"}, {"device", name_}, {"why", server_->end_reason()}});
    hooks_.before_detach();
    server_.reset();
  }

 private:
  arkiosk::hil::usbip::UsbDevice& device_;
  std::string name_, vhci_;
  Hooks hooks_;
  std::unique_ptr<arkiosk::hil::usbip::Server> server_;
};

// The loop both devices run: the control FIFO's unplug, replug and quit, a signal or
// --seconds to stop; any other command goes to device_command (false: not one of its).
// poll_ms says how long to wait for a command (a device with work due sooner says so).
int serve(ControlFifo& control, Plug& plug, double seconds, const std::function<int()>& poll_ms,
          const std::function<bool(const std::string&)>& device_command, const std::string& commands) {
  if (!plug.plug()) return 1;
  const auto start = std::chrono::steady_clock::now();
  int status = 0;
  while (stop_signal == 0) {
    if (seconds > 0 && std::chrono::steady_clock::now() - start >= std::chrono::duration<double>(seconds)) break;
    const std::string command = control.next(poll_ms());
    if (command == "quit") break;
    if (command == "unplug") {
      plug.unplug("unplug");
    } else if (command == "replug") {
      plug.unplug("replug");
      if (!plug.plug()) {
        status = 1;
        break;
      }
    } else if (!command.empty() && !device_command(command)) {
      say("bad command '" + command + "' (" + commands + ")");
    }
    plug.notice_drop();
  }
  plug.unplug("stop");
  return status;
}

// The buttons on the CP2112: Up, Down, OK and Back on GPIO.0-3, each a switch to
// ground with a pull-up (a press reads 0). Presses are a timeline of level changes,
// the contact bounce included, played by the main loop to the millisecond.
class ButtonBoard {
 public:
  explicit ButtonBoard(arkiosk::hil::usbip::UsbCp2112& device) : device_(device) {}
  static int line_of(const std::string& button) {
    static const std::map<std::string, int> lines = {{"up", 0}, {"down", 1}, {"ok", 2}, {"back", 3}};
    auto it = lines.find(button);
    return it == lines.end() ? -1 : it->second;
  }
  // A press: closed at now, held hold_ms, chattering bounce_ms at each end (an edge a
  // millisecond), as the emulated chip plays its scripts; reported once it is over.
  void press(const std::string& button, double hold_ms, double bounce_ms) {
    const unsigned line = unsigned(line_of(button));
    const arkiosk::TimeNs t0 = arkiosk::monotonic_ns();
    const auto edges = arkiosk::hil::press_edges({{line, 0.0, hold_ms, bounce_ms, 1.0}}, t0, true);
    for (const auto& e : edges) plan_.emplace(e.t, Change{int(e.line), e.high, {}});
    const arkiosk::TimeNs up = t0 + arkiosk::TimeNs(hold_ms * 1e6);
    plan_.emplace(edges.back().t + 1'000'000, Change{int(line), true, button, t0, up});
  }
  void set(const std::string& button, bool pressed) {
    device_.set_input(line_of(button), !pressed);
    emit({{"event", pressed ? "hold" : "release"}, {"button", button}, {"line", line_of(button)}});
  }
  // Plays what is due; the ms until the next change (or `idle` if none is planned).
  int play(int idle) {
    const arkiosk::TimeNs now = arkiosk::monotonic_ns();
    while (!plan_.empty() && plan_.begin()->first <= now) {
      const Change c = plan_.begin()->second;
      plan_.erase(plan_.begin());
      device_.set_input(c.line, c.high);
      if (!c.button.empty())  // the press is over: say when its contact closed and opened
        emit({{"event", "press"}, {"button", c.button}, {"line", c.line}, {"down_ns", c.down_ns}, {"up_ns", c.up_ns}});
    }
    if (plan_.empty()) return idle;
    return int(std::clamp<arkiosk::TimeNs>((plan_.begin()->first - now) / 1'000'000, 0, idle));
  }

 private:
  struct Change {
    int line;
    bool high;
    std::string button;  // set on the step after a press's last edge: its report
    arkiosk::TimeNs down_ns = 0, up_ns = 0;
  };
  arkiosk::hil::usbip::UsbCp2112& device_;
  std::multimap<arkiosk::TimeNs, Change> plan_;
};

// The driver's polling as the device saw it: the median interval between level reads
// that followed each other within half a second (one poll after another).
double median_poll_ms(const std::vector<arkiosk::TimeNs>& reads) {
  std::vector<double> gaps;
  for (std::size_t i = 1; i < reads.size(); ++i)
    if (const double ms = double(reads[i] - reads[i - 1]) * 1e-6; ms < 500) gaps.push_back(ms);
  if (gaps.empty()) return 0;
  std::nth_element(gaps.begin(), gaps.begin() + std::ptrdiff_t(gaps.size() / 2), gaps.end());
  return gaps[gaps.size() / 2];
}

int run_buttons(ControlFifo& control, const std::string& vhci, double seconds) {
  arkiosk::hil::usbip::UsbCp2112 device;
  ButtonBoard board(device);
  Plug plug(device, "buttons", vhci, {});
  const int status = serve(
      control, plug, seconds, [&] { return board.play(50); },
      [&](const std::string& command) {
        std::istringstream words(command);
        std::string verb, button;
        double hold_ms = 0, bounce_ms = 0;
        words >> verb >> button;
        if (ButtonBoard::line_of(button) < 0) return false;
        if (verb == "press" && (words >> hold_ms) && hold_ms > 0 && hold_ms < 600'000) {
          if (!(words >> bounce_ms)) bounce_ms = 0;
          if (bounce_ms < 0 || bounce_ms > 20 || 2 * bounce_ms >= hold_ms) return false;  // trains must not overlap
          board.press(button, hold_ms, bounce_ms);
          return true;
        }
        if (verb != "hold" && verb != "release") return false;
        board.set(button, verb == "hold");
        return true;
      },
      "press BUTTON HOLD_MS [BOUNCE_MS], hold BUTTON, release BUTTON, unplug, replug, quit; BUTTON is up, down, "
      "ok or back; BOUNCE_MS 0-20 and under half of HOLD_MS");
  const auto c = device.counters();
  emit({{"event", "stopped"},
        {"level_reads", c.level_reads},
        {"config_writes", c.config_writes},
        {"latch_writes", c.latch_writes},
        {"refused", c.refused},
        {"poll_interval_ms_median", median_poll_ms(device.take_level_reads())}});
  return status;
}

// The webcam: the image at each of its sizes. With a save folder, each format and size
// it streams is kept there once, as sent (FORMAT-WxH.yuyv, .nv12 or .jpg) beside the picture
// it was made from (rgb-WxH.ppm), for a test to compare what arrived with.
int run_camera(ControlFifo& control, const std::string& vhci, double seconds, arkiosk::hil::usbip::WebcamPictures pictures,
               const std::string& save) {
  namespace usbip = arkiosk::hil::usbip;
  std::mutex saved_mutex;
  std::set<std::string> saved;
  const auto keep = [&](usbip::UvcFormat format, usbip::UvcFrameSize size, const std::vector<std::uint8_t>& bytes) {
    const std::string dims = std::to_string(size.width) + "x" + std::to_string(size.height);
    const std::string name = usbip::uvc_format_name(format) + ("-" + dims);
    {
      const std::lock_guard lock(saved_mutex);
      if (save.empty() || !saved.insert(name).second) return;
    }
    const std::string extension = format == usbip::UvcFormat::mjpeg ? ".jpg" : std::string(".") + usbip::uvc_format_name(format);
    std::ofstream(save + "/" + name + extension, std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    const auto rgb = pictures.rgb(size);
    std::ofstream ppm(save + "/rgb-" + dims + ".ppm", std::ios::binary);
    ppm << "P6\n" << size.width << " " << size.height << "\n255\n";
    ppm.write(reinterpret_cast<const char*>(rgb.data()), std::streamsize(rgb.size()));
    emit({{"event", "stream"}, {"format", usbip::uvc_format_name(format)}, {"size", dims},
          {"frame_bytes", bytes.size()}});
  };
  usbip::UsbUvcCameraOptions options;
  options.frames = [&](usbip::UvcFormat format, usbip::UvcFrameSize size, std::uint64_t frame) {
    const std::vector<std::uint8_t>& bytes = pictures.frame(format, size);
    if (frame == 0) keep(format, size, bytes);
    return bytes;
  };
  usbip::UsbUvcCamera device(options);
  Plug::Hooks hooks;
  hooks.before_attach = [&] { device.power_cycle(); };  // the kernel's first requests meet the fresh camera
  hooks.after_attach = [&](usbip::Server& server) { device.power_on(server); };
  hooks.before_detach = [&] { device.power_off(); };
  Plug plug(device, "camera", vhci, hooks);
  const int status = serve(
      control, plug, seconds, [] { return 50; }, [](const std::string&) { return false; }, "unplug, replug, quit");
  const auto c = device.counters();
  emit({{"event", "stopped"},
        {"probes", c.probes},
        {"commits", c.commits},
        {"streams", c.streams},
        {"frames_sent", c.frames_sent},
        {"payloads", c.payloads},
        {"refused", c.refused}});
  return status;
}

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
  auto* buttons = app.add_subcommand("buttons", "the field buttons on a CP2112 USB-HID to GPIO bridge (hid-cp2112)");
  std::string buttons_control;
  double buttons_seconds = 0;
  buttons->add_option("--control", buttons_control,
                      "a FIFO to read commands from: press BUTTON HOLD_MS [BOUNCE_MS], hold, release, unplug, "
                      "replug, quit")
      ->check(CLI::ExistingFile);
  buttons->add_option("--seconds", buttons_seconds, "stop after this long (0: at quit or a signal)")
      ->check(CLI::NonNegativeNumber);
  buttons->add_option("--vhci", vhci, "vhci_hcd's sysfs folder");
  auto* camera = app.add_subcommand("camera", "a UVC 1.1 webcam (YUYV and MJPEG, 640x480 and 1280x720, bulk) for uvcvideo");
  std::string camera_control, image, save;
  double camera_seconds = 0;
  camera->add_option("--image", image, "the picture it streams (a render of the emulated world), at any size")
      ->required()->check(CLI::ExistingFile);
  camera->add_option("--save", save, "a folder to keep each format and size it streams in, as sent, and its picture")
      ->check(CLI::ExistingDirectory);
  camera->add_option("--control", camera_control, "a FIFO to read commands from: unplug, replug, quit")
      ->check(CLI::ExistingFile);
  camera->add_option("--seconds", camera_seconds, "stop after this long (0: at quit or a signal)")
      ->check(CLI::NonNegativeNumber);
  camera->add_option("--vhci", vhci, "vhci_hcd's sysfs folder");
  CLI11_PARSE(app, argc, argv);

  if (*camera) {
    auto pictures = arkiosk::hil::usbip::WebcamPictures::load(image);
    if (!pictures) {
      say(pictures.error().message);
      return 2;
    }
    ControlFifo control(camera_control);
    if (!ready_to_serve(control, camera_control)) return 2;
    return run_camera(control, vhci, camera_seconds, std::move(*pictures), save);
  }

  if (*buttons) {
    ControlFifo control(buttons_control);
    if (!ready_to_serve(control, buttons_control)) return 2;
    return run_buttons(control, vhci, buttons_seconds);
  }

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
  if (!ready_to_serve(control, control_path)) return 2;

  usbip::UsbTracker device(arkiosk::hil::motion_from(poses), options);
  Plug::Hooks hooks;
  hooks.before_attach = [&] { device.power_cycle(); };  // the kernel's first requests meet the fresh device
  hooks.after_attach = [&](usbip::Server& server) { device.power_on(server); };
  hooks.before_detach = [&] { device.power_off(); };
  hooks.attached_fields = [&] {
    return nlohmann::json{{"serial", options.serial}, {"clock_origin_ns", device.clock_origin_ns()}};
  };
  Plug plug(device, "tracker", vhci, hooks);
  int status = serve(
      control, plug, seconds, [] { return 50; }, [](const std::string&) { return false; }, "unplug, replug, quit");
  const auto c = device.counters();
  const auto refused = device.refused_sequences();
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
