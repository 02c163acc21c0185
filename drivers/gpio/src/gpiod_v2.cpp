// libgpiod 2 (the v2 API: Debian 13, Raspberry Pi OS trixie, Yocto): the LineEvents
// adapter of line_events.hpp. Each button is a request of one line, for both edges,
// stamped on CLOCK_MONOTONIC (the v2 default). The kernel numbers each line's events: a
// gap in the numbers is edges lost to a full queue, which the kernel empties oldest
// first, so the newest edges (and the level they end on) still arrive; the gaps are
// counted.
#include <gpiod.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>

#include "line_events.hpp"

namespace arkiosk::gpio::detail {
namespace {

template <typename T, void (*Free)(T*)>
struct Deleter {
  void operator()(T* p) const { Free(p); }
};
using Chip = std::unique_ptr<gpiod_chip, Deleter<gpiod_chip, gpiod_chip_close>>;
using ChipInfo = std::unique_ptr<gpiod_chip_info, Deleter<gpiod_chip_info, gpiod_chip_info_free>>;
using LineInfo = std::unique_ptr<gpiod_line_info, Deleter<gpiod_line_info, gpiod_line_info_free>>;
using Settings = std::unique_ptr<gpiod_line_settings, Deleter<gpiod_line_settings, gpiod_line_settings_free>>;
using LineConfig_ = std::unique_ptr<gpiod_line_config, Deleter<gpiod_line_config, gpiod_line_config_free>>;
using RequestConfig = std::unique_ptr<gpiod_request_config, Deleter<gpiod_request_config, gpiod_request_config_free>>;
using Request = std::unique_ptr<gpiod_line_request, Deleter<gpiod_line_request, gpiod_line_request_release>>;
using EventBuffer =
    std::unique_ptr<gpiod_edge_event_buffer, Deleter<gpiod_edge_event_buffer, gpiod_edge_event_buffer_free>>;

constexpr std::size_t kBatch = 16;
// The kernel's queue for each button, in events. Its default is 16, and a contact that
// bounces for 5 ms at a quarter of a millisecond makes 20 edges on each of closing and
// opening: a reader a few milliseconds late would lose some. 256 holds several bouncy
// presses (12 KiB of kernel memory a button).
constexpr std::size_t kKernelQueue = 256;

class GpiodV2Line final : public LineEvents {
 public:
  GpiodV2Line(Request request, EventBuffer buffer, unsigned offset, std::string name)
      : request_(std::move(request)), buffer_(std::move(buffer)), offset_(offset), name_(std::move(name)) {}
  int fd() const override { return gpiod_line_request_get_fd(request_.get()); }
  Result<bool> level() override {
    const gpiod_line_value v = gpiod_line_request_get_value(request_.get(), offset_);
    if (v == GPIOD_LINE_VALUE_ERROR) return fail(Errc::device, name_ + ": cannot read its level: " + std::strerror(errno));
    return v == GPIOD_LINE_VALUE_ACTIVE;  // not active-low: active is high
  }
  Result<std::size_t> read(std::span<RawEdge> out) override {
    const std::size_t want = std::min(out.size(), kBatch);
    const int n = gpiod_line_request_read_edge_events(request_.get(), buffer_.get(), want);
    if (n < 0) return fail(Errc::device, name_ + ": cannot read its events: " + std::strerror(errno));
    const TimeNs mono = monotonic_ns(), real = wall_clock_ns();
    for (int i = 0; i < n; ++i) {
      gpiod_edge_event* e = gpiod_edge_event_buffer_get_event(buffer_.get(), static_cast<unsigned long>(i));
      const unsigned long seqno = gpiod_edge_event_get_line_seqno(e);
      if (seqno > last_seqno_ + 1) lost_ += seqno - last_seqno_ - 1;  // numbered from 1
      last_seqno_ = seqno;
      const auto kernel = static_cast<TimeNs>(gpiod_edge_event_get_timestamp_ns(e));
      out[static_cast<std::size_t>(i)] = {to_monotonic(kernel, mono, real),
                                          gpiod_edge_event_get_event_type(e) == GPIOD_EDGE_EVENT_RISING_EDGE};
    }
    return static_cast<std::size_t>(n);
  }
  const std::string& name() const override { return name_; }
  std::uint64_t lost() const override { return lost_; }

 private:
  Request request_;
  EventBuffer buffer_;
  unsigned offset_;
  std::string name_;
  unsigned long last_seqno_ = 0;  // none yet: the kernel numbers a line's events from 1
  std::uint64_t lost_ = 0;
};

// libgpiod 2 opens a chip by path only. The configuration may name it as libgpiod 1's
// lookup did: a path, "gpiochipN", a number, or the chip's label.
Result<Chip> open_chip(const std::string& chip) {
  const auto open = [](const std::string& path) { return Chip(gpiod_chip_open(path.c_str())); };
  const auto cannot = [&](int e) {
    return fail(e == ENOENT ? Errc::not_found : Errc::device,
                "GPIO chip '" + chip + "': cannot open it: " + std::strerror(e));
  };
  if (chip.starts_with("/")) {
    if (Chip c = open(chip)) return c;
    return cannot(errno);
  }
  if (is_number(chip) || chip.starts_with("gpiochip")) {
    if (Chip c = open("/dev/" + (is_number(chip) ? "gpiochip" + chip : chip))) return c;
    return cannot(errno);
  }
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator("/dev", ec)) {
    if (!entry.path().filename().string().starts_with("gpiochip")) continue;
    Chip c = open(entry.path().string());
    if (!c) continue;
    const ChipInfo info(gpiod_chip_get_info(c.get()));
    if (info && chip == gpiod_chip_info_get_label(info.get())) return c;
  }
  return cannot(ENOENT);
}

}  // namespace

Result<std::unique_ptr<LineEvents>> open_line_events(const LineConfig& cfg, const std::string& consumer) {
  if (!any_gpio_chip())
    return fail(Errc::not_found, "GPIO chip '" + cfg.chip + "': cannot open it: there is no GPIO chip (/dev/gpiochip*)");
  auto chip = open_chip(cfg.chip);
  if (!chip) return tl::unexpected(chip.error());
  const ChipInfo info(gpiod_chip_get_info(chip->get()));
  if (!info) return fail(Errc::device, "GPIO chip '" + cfg.chip + "': cannot read its info: " + std::strerror(errno));
  const std::string chip_name = gpiod_chip_info_get_name(info.get());
  const auto lines = static_cast<unsigned>(gpiod_chip_info_get_num_lines(info.get()));
  unsigned offset = 0;
  if (is_number(cfg.line)) {
    offset = static_cast<unsigned>(std::atoi(cfg.line.c_str()));
    if (offset >= lines)
      return fail(Errc::not_found, chip_name + ": no line " + cfg.line + " (it has lines 0 to " +
                                       std::to_string(lines == 0 ? 0 : lines - 1) + ")");
  } else {
    const int found = cfg.line.empty() ? -1 : gpiod_chip_get_line_offset_from_name(chip->get(), cfg.line.c_str());
    if (found < 0) return fail(Errc::not_found, chip_name + ": no line named '" + cfg.line + "'");
    offset = static_cast<unsigned>(found);
  }
  const LineInfo line_info(gpiod_chip_get_line_info(chip->get(), offset));
  if (!line_info) return fail(Errc::device, chip_name + " line " + std::to_string(offset) + ": cannot read its info: " + std::strerror(errno));
  std::string name = chip_name + " line " + std::to_string(offset);
  if (const char* n = gpiod_line_info_get_name(line_info.get()); n && *n) name += std::string(" '") + n + "'";

  const Settings settings(gpiod_line_settings_new());
  const LineConfig_ line_config(gpiod_line_config_new());
  const RequestConfig request_config(gpiod_request_config_new());
  EventBuffer buffer(gpiod_edge_event_buffer_new(kBatch));
  if (!settings || !line_config || !request_config || !buffer)
    return fail(Errc::device, name + ": cannot make a line request: " + std::strerror(errno));
  gpiod_line_settings_set_direction(settings.get(), GPIOD_LINE_DIRECTION_INPUT);
  gpiod_line_settings_set_edge_detection(settings.get(), GPIOD_LINE_EDGE_BOTH);
  if (gpiod_line_config_add_line_settings(line_config.get(), &offset, 1, settings.get()) != 0)
    return fail(Errc::device, name + ": cannot make a line request: " + std::strerror(errno));
  gpiod_request_config_set_consumer(request_config.get(), consumer.c_str());
  gpiod_request_config_set_event_buffer_size(request_config.get(), kKernelQueue);
  Request request(gpiod_chip_request_lines(chip->get(), request_config.get(), line_config.get()));
  if (!request) {
    const int e = errno;
    const LineInfo now(gpiod_chip_get_line_info(chip->get(), offset));
    const char* user = now ? gpiod_line_info_get_consumer(now.get()) : nullptr;
    return fail(Errc::device, name + ": cannot request its edge events: " + std::strerror(e) +
                                  (user && *user ? std::string(" (in use by '") + user + "')" : std::string()));
  }
  // The request holds its own descriptor: the chip may close.
  return std::unique_ptr<LineEvents>(new GpiodV2Line(std::move(request), std::move(buffer), offset, std::move(name)));
}

std::string library_version() { return std::string("libgpiod ") + gpiod_api_version(); }

}  // namespace arkiosk::gpio::detail
