#pragma once
// The emulated chip's reading of a v2 line configuration (struct gpio_v2_line_config),
// as the kernel's gpiolib-cdev reads it: each requested line's flags (the default, or
// an attribute's for the lines in its mask) and debounce period, and the checks that
// refuse a bad one with EINVAL. Pure functions: tests/hil/gpio_v2_config_test.cpp.
#include <linux/gpio.h>

#include <cstdint>
#include <vector>

namespace arkiosk::hil::gpio_v2 {

struct LineSettings {
  std::uint64_t flags = 0;
  std::uint32_t debounce_us = 0;
};

// 0 when the flags are ones a request may carry, consistently (the kernel's
// gpio_v2_line_flags_validate); EINVAL otherwise. The emulated lines are buttons, so an
// output is refused too (EPERM): the box never drives them.
int check_flags(std::uint64_t flags);

// Each of `num_lines` lines' settings, or the errno the kernel would give: EINVAL for a
// bad count, padding or flags, or a debounce on a line that is not an input; EPERM for
// an output.
struct Parsed {
  int error = 0;
  std::vector<LineSettings> lines;
};
Parsed parse_config(const gpio_v2_line_config& config, unsigned num_lines);

// The request's own checks: 1 to GPIO_V2_LINES_MAX offsets below `chip_lines`, zero
// padding. 0 or EINVAL.
int check_request(const gpio_v2_line_request& request, unsigned chip_lines);
// A line named twice: the kernel's second request of it fails, EBUSY (checked after
// the config, as the kernel does). 0 or EBUSY.
int check_distinct(const gpio_v2_line_request& request);

// The kernel's queue size for a request: as asked, or 16 events per line when 0, at
// most 16 per line of the most a request may hold, rounded up to a power of two (kfifo).
std::size_t event_buffer_size(const gpio_v2_line_request& request);

}  // namespace arkiosk::hil::gpio_v2
