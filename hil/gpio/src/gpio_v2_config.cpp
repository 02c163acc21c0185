#include "gpio_v2_config.hpp"

#include <cerrno>
#include <iterator>

namespace arkiosk::hil::gpio_v2 {
namespace {

constexpr std::uint64_t kValidFlags =
    GPIO_V2_LINE_FLAG_ACTIVE_LOW | GPIO_V2_LINE_FLAG_INPUT | GPIO_V2_LINE_FLAG_OUTPUT |
    GPIO_V2_LINE_FLAG_EDGE_RISING | GPIO_V2_LINE_FLAG_EDGE_FALLING | GPIO_V2_LINE_FLAG_OPEN_DRAIN |
    GPIO_V2_LINE_FLAG_OPEN_SOURCE | GPIO_V2_LINE_FLAG_BIAS_PULL_UP | GPIO_V2_LINE_FLAG_BIAS_PULL_DOWN |
    GPIO_V2_LINE_FLAG_BIAS_DISABLED | GPIO_V2_LINE_FLAG_EVENT_CLOCK_REALTIME | GPIO_V2_LINE_FLAG_EVENT_CLOCK_HTE;

template <typename T, std::size_t N>
bool all_zero(const T (&words)[N]) {
  for (const T& w : words)
    if (w != 0) return false;
  return true;
}

int bits(std::uint64_t v) { return __builtin_popcountll(v); }

}  // namespace

int check_flags(std::uint64_t flags) {
  if (flags & ~kValidFlags) return EINVAL;
  const bool input = flags & GPIO_V2_LINE_FLAG_INPUT, output = flags & GPIO_V2_LINE_FLAG_OUTPUT;
  if (input && output) return EINVAL;
  const std::uint64_t edges = GPIO_V2_LINE_FLAG_EDGE_RISING | GPIO_V2_LINE_FLAG_EDGE_FALLING;
  if ((flags & edges) && !input) return EINVAL;  // edges only on an input
  // Debian's kernel has no hardware timestamping engine (CONFIG_HTE): the kernel says so.
  if (flags & GPIO_V2_LINE_FLAG_EVENT_CLOCK_HTE) return EOPNOTSUPP;
  const std::uint64_t drive = GPIO_V2_LINE_FLAG_OPEN_DRAIN | GPIO_V2_LINE_FLAG_OPEN_SOURCE;
  if ((flags & drive) && !output) return EINVAL;  // a drive only on an output
  if (bits(flags & drive) > 1) return EINVAL;
  const std::uint64_t bias = GPIO_V2_LINE_FLAG_BIAS_PULL_UP | GPIO_V2_LINE_FLAG_BIAS_PULL_DOWN |
                             GPIO_V2_LINE_FLAG_BIAS_DISABLED;
  if ((flags & bias) && !input && !output) return EINVAL;  // a bias needs a direction
  if (bits(flags & bias) > 1) return EINVAL;
  if (output) return EPERM;
  return 0;
}

Parsed parse_config(const gpio_v2_line_config& config, unsigned num_lines) {
  Parsed out;
  if (num_lines == 0 || num_lines > GPIO_V2_LINES_MAX || config.num_attrs > GPIO_V2_LINE_NUM_ATTRS_MAX ||
      !all_zero(config.padding)) {
    out.error = EINVAL;
    return out;
  }
  out.lines.assign(num_lines, LineSettings{config.flags, 0});
  // As the kernel reads them (gpio_v2_line_config_flags, _debounced): the first
  // attribute of a kind whose mask holds the line wins; kinds it does not know are
  // passed over.
  std::vector<bool> flagged(num_lines, false), debounced(num_lines, false);
  for (std::uint32_t a = 0; a < config.num_attrs; ++a) {
    const gpio_v2_line_config_attribute& attr = config.attrs[a];
    for (unsigned i = 0; i < num_lines; ++i) {
      if (!(attr.mask & (std::uint64_t{1} << i))) continue;
      if (attr.attr.id == GPIO_V2_LINE_ATTR_ID_FLAGS && !flagged[i]) {
        out.lines[i].flags = attr.attr.flags;
        flagged[i] = true;
      }
      if (attr.attr.id == GPIO_V2_LINE_ATTR_ID_DEBOUNCE && !debounced[i]) {
        out.lines[i].debounce_us = attr.attr.debounce_period_us;
        debounced[i] = true;
      }
    }
  }
  for (unsigned i = 0; i < num_lines; ++i) {
    out.error = check_flags(out.lines[i].flags);
    // A debounce attribute, even of 0 us, needs an input.
    if (out.error == 0 && debounced[i] && !(out.lines[i].flags & GPIO_V2_LINE_FLAG_INPUT)) out.error = EINVAL;
    if (out.error) return out;
  }
  return out;
}

int check_request(const gpio_v2_line_request& request, unsigned chip_lines) {
  if (request.num_lines == 0 || request.num_lines > GPIO_V2_LINES_MAX || !all_zero(request.padding)) return EINVAL;
  for (std::uint32_t i = 0; i < request.num_lines; ++i)
    if (request.offsets[i] >= chip_lines) return EINVAL;
  return 0;
}

int check_distinct(const gpio_v2_line_request& request) {
  std::uint64_t seen = 0;
  for (std::uint32_t i = 0; i < request.num_lines; ++i) {
    const std::uint64_t bit = std::uint64_t{1} << (request.offsets[i] % 64);
    if (seen & bit) return EBUSY;  // the kernel: the second request of the line fails
    seen |= bit;
  }
  return 0;
}

std::size_t event_buffer_size(const gpio_v2_line_request& request) {
  const std::size_t most = std::size_t{16} * GPIO_V2_LINES_MAX;
  std::size_t size = request.event_buffer_size == 0 ? std::size_t{16} * request.num_lines
                                                    : std::min<std::size_t>(request.event_buffer_size, most);
  std::size_t kfifo = 1;  // kfifo_alloc rounds up to a power of two
  while (kfifo < size) kfifo <<= 1;
  return kfifo;
}

}  // namespace arkiosk::hil::gpio_v2
