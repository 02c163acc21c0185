// libgpiod 1.6 (the v1 API): the LineEvents adapter of line_events.hpp.
#include <gpiod.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "line_events.hpp"

namespace arkiosk::gpio::detail {
namespace {

class GpiodV1Line final : public LineEvents {
 public:
  GpiodV1Line(gpiod_chip* chip, gpiod_line* line, std::string name) : chip_(chip), line_(line), name_(std::move(name)) {}
  ~GpiodV1Line() override {
    gpiod_line_release(line_);
    gpiod_chip_close(chip_);
  }
  int fd() const override { return gpiod_line_event_get_fd(line_); }
  Result<bool> level() override {
    const int v = gpiod_line_get_value(line_);
    if (v < 0) return fail(Errc::device, name_ + ": cannot read its level: " + std::strerror(errno));
    return v == 1;
  }
  Result<std::size_t> read(std::span<RawEdge> out) override {
    gpiod_line_event events[16];
    const unsigned want = static_cast<unsigned>(std::min<std::size_t>(out.size(), 16));
    const int n = gpiod_line_event_read_multiple(line_, events, want);
    if (n < 0) return fail(Errc::device, name_ + ": cannot read its events: " + std::strerror(errno));
    const TimeNs mono = monotonic_ns(), real = wall_clock_ns();
    for (int i = 0; i < n; ++i) {
      const TimeNs kernel = static_cast<TimeNs>(events[i].ts.tv_sec) * 1'000'000'000 + events[i].ts.tv_nsec;
      out[static_cast<std::size_t>(i)] = {to_monotonic(kernel, mono, real), events[i].event_type == GPIOD_LINE_EVENT_RISING_EDGE};
    }
    return static_cast<std::size_t>(n);
  }
  const std::string& name() const override { return name_; }

 private:
  gpiod_chip* chip_;
  gpiod_line* line_;
  std::string name_;
};

}  // namespace

Result<std::unique_ptr<LineEvents>> open_line_events(const LineConfig& cfg, const std::string& consumer) {
  if (!any_gpio_chip())
    return fail(Errc::not_found, "GPIO chip '" + cfg.chip + "': cannot open it: there is no GPIO chip (/dev/gpiochip*)");
  gpiod_chip* chip = gpiod_chip_open_lookup(cfg.chip.c_str());
  if (!chip) {
    return fail(errno == ENOENT ? Errc::not_found : Errc::device,
                "GPIO chip '" + cfg.chip + "': cannot open it: " + std::strerror(errno));
  }
  const std::string chip_name = gpiod_chip_name(chip);
  gpiod_line* line = nullptr;
  if (is_number(cfg.line)) {
    const unsigned offset = static_cast<unsigned>(std::atoi(cfg.line.c_str()));
    line = offset < gpiod_chip_num_lines(chip) ? gpiod_chip_get_line(chip, offset) : nullptr;
    if (!line) {
      const unsigned lines = gpiod_chip_num_lines(chip);
      gpiod_chip_close(chip);
      return fail(Errc::not_found, chip_name + ": no line " + cfg.line + " (it has lines 0 to " +
                                       std::to_string(lines == 0 ? 0 : lines - 1) + ")");
    }
  } else {
    line = cfg.line.empty() ? nullptr : gpiod_chip_find_line(chip, cfg.line.c_str());
    if (!line) {
      gpiod_chip_close(chip);
      return fail(Errc::not_found, chip_name + ": no line named '" + cfg.line + "'");
    }
  }
  std::string name = chip_name + " line " + std::to_string(gpiod_line_offset(line));
  if (const char* n = gpiod_line_name(line); n && *n) name += std::string(" '") + n + "'";
  if (gpiod_line_request_both_edges_events(line, consumer.c_str()) != 0) {
    const int e = errno;
    const char* user = gpiod_line_consumer(line);
    gpiod_chip_close(chip);
    return fail(Errc::device, name + ": cannot request its edge events: " + std::strerror(e) +
                                  (user && *user ? std::string(" (in use by '") + user + "')" : std::string()));
  }
  return std::unique_ptr<LineEvents>(new GpiodV1Line(chip, line, std::move(name)));
}

std::string library_version() { return std::string("libgpiod ") + gpiod_version_string(); }

}  // namespace arkiosk::gpio::detail
