// The emulated GPIO chip's v2 character-device ABI, spoken to with the kernel's own
// structs and ioctls (linux/gpio.h), no libgpiod in between: what libgpiod 2 relies on
// must answer as the kernel's gpiolib-cdev does. Runs under umockdev-wrapper.
#include <fcntl.h>
#include <linux/gpio.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "arkiosk/core/time.hpp"
#include "arkiosk/hil_gpio/gpio_chip_emulator.hpp"

namespace arkiosk {
namespace {

constexpr std::uint64_t kBoth = GPIO_V2_LINE_FLAG_EDGE_RISING | GPIO_V2_LINE_FLAG_EDGE_FALLING;

class GpioUapiV2 : public ::testing::Test {
 protected:
  void SetUp() override {
    auto c = hil::GpioChipEmulator::start();
    ASSERT_TRUE(c) << c.error().message;
    chip_ = std::move(*c);
    chip_fd_ = ::open("/dev/gpiochip0", O_RDWR | O_CLOEXEC);
    ASSERT_GE(chip_fd_, 0) << std::strerror(errno);
  }
  void TearDown() override {
    for (int fd : request_fds_) ::close(fd);
    if (chip_fd_ >= 0) ::close(chip_fd_);
  }

  // A request of `offsets` with `flags`; its fd, or -errno.
  int request(std::vector<unsigned> offsets, std::uint64_t flags, std::uint32_t buffer = 0,
              const char* consumer = "uapi-test") {
    gpio_v2_line_request req{};
    for (std::size_t i = 0; i < offsets.size(); ++i) req.offsets[i] = offsets[i];
    req.num_lines = static_cast<std::uint32_t>(offsets.size());
    req.config.flags = flags;
    req.event_buffer_size = buffer;
    std::strncpy(req.consumer, consumer, sizeof req.consumer - 1);
    return submit(req);
  }
  int submit(gpio_v2_line_request& req) {
    if (::ioctl(chip_fd_, GPIO_V2_GET_LINE_IOCTL, &req) != 0) return -errno;
    request_fds_.push_back(req.fd);
    return req.fd;
  }
  gpio_v2_line_info info(unsigned offset, unsigned long ioctl_request = GPIO_V2_GET_LINEINFO_IOCTL) {
    gpio_v2_line_info i{};
    i.offset = offset;
    EXPECT_EQ(::ioctl(chip_fd_, ioctl_request, &i), 0) << std::strerror(errno);
    return i;
  }
  // Whatever events are waiting (after at most `wait_ms` for the first).
  template <typename Event>
  std::vector<Event> read_events(int fd, int wait_ms = 1000) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, wait_ms) <= 0) return {};
    std::vector<Event> out(64);
    const ssize_t n = ::read(fd, out.data(), out.size() * sizeof(Event));
    EXPECT_GE(n, 0) << std::strerror(errno);
    out.resize(n > 0 ? static_cast<std::size_t>(n) / sizeof(Event) : 0);
    return out;
  }

  std::unique_ptr<hil::GpioChipEmulator> chip_;
  int chip_fd_ = -1;
  std::vector<int> request_fds_;
};

TEST_F(GpioUapiV2, LineInfoNamesEachInputAndRefusesWhatTheKernelRefuses) {
  gpiochip_info chip{};
  ASSERT_EQ(::ioctl(chip_fd_, GPIO_GET_CHIPINFO_IOCTL, &chip), 0);
  EXPECT_STREQ(chip.name, "gpiochip0");
  EXPECT_EQ(chip.lines, 4u);
  const gpio_v2_line_info ok = info(2);
  EXPECT_STREQ(ok.name, "BTN_OK");
  EXPECT_EQ(ok.offset, 2u);
  EXPECT_EQ(ok.flags, GPIO_V2_LINE_FLAG_INPUT) << "an input, and free";
  EXPECT_STREQ(ok.consumer, "");
  gpio_v2_line_info bad{};
  bad.offset = 4;
  EXPECT_EQ(::ioctl(chip_fd_, GPIO_V2_GET_LINEINFO_IOCTL, &bad), -1);
  EXPECT_EQ(errno, EINVAL) << "no line 4";
  bad.offset = 1;
  bad.padding[0] = 1;
  EXPECT_EQ(::ioctl(chip_fd_, GPIO_V2_GET_LINEINFO_IOCTL, &bad), -1);
  EXPECT_EQ(errno, EINVAL) << "padding must be zero";
}

TEST_F(GpioUapiV2, ARequestOfTwoLinesNumbersItsEventsAndEachLinesOwn) {
  const int fd = request({1, 2}, GPIO_V2_LINE_FLAG_INPUT | kBoth);
  ASSERT_GE(fd, 0) << std::strerror(-fd);
  const gpio_v2_line_info used = info(2);
  EXPECT_EQ(used.flags, GPIO_V2_LINE_FLAG_USED | GPIO_V2_LINE_FLAG_INPUT | kBoth);
  EXPECT_STREQ(used.consumer, "uapi-test");

  const TimeNs before = monotonic_ns();
  chip_->set_level(2, false);  // idle high: a press pulls it low, a falling edge
  chip_->set_level(1, false);
  chip_->set_level(2, true);
  std::vector<gpio_v2_line_event> events;
  for (int tries = 0; tries < 10 && events.size() < 3; ++tries) {
    auto more = read_events<gpio_v2_line_event>(fd);
    events.insert(events.end(), more.begin(), more.end());
  }
  ASSERT_EQ(events.size(), 3u);
  const std::uint32_t offsets[] = {2, 1, 2}, ids[] = {GPIO_V2_LINE_EVENT_FALLING_EDGE, GPIO_V2_LINE_EVENT_FALLING_EDGE,
                                                       GPIO_V2_LINE_EVENT_RISING_EDGE};
  const std::uint32_t line_seqnos[] = {1, 1, 2};
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(events[i].offset, offsets[i]) << i;
    EXPECT_EQ(events[i].id, ids[i]) << i;
    EXPECT_EQ(events[i].seqno, i + 1) << "the request's numbering";
    EXPECT_EQ(events[i].line_seqno, line_seqnos[i]) << "the line's numbering";
    EXPECT_GE(static_cast<TimeNs>(events[i].timestamp_ns), before) << "CLOCK_MONOTONIC, the v2 default";
    EXPECT_LE(static_cast<TimeNs>(events[i].timestamp_ns), monotonic_ns());
  }
  gpio_v2_line_values values{};
  values.mask = 0b11;  // both of the request's lines, in its order: 1 then 2
  ASSERT_EQ(::ioctl(fd, GPIO_V2_LINE_GET_VALUES_IOCTL, &values), 0) << std::strerror(errno);
  EXPECT_EQ(values.bits, 0b10u) << "line 1 low, line 2 high";
}

TEST_F(GpioUapiV2, ActiveLowTurnsEdgesOverAndANewConfigTakesEffectAndIsWatched) {
  EXPECT_EQ(info(0, GPIO_V2_GET_LINEINFO_WATCH_IOCTL).flags, GPIO_V2_LINE_FLAG_INPUT);
  const int fd = request({0}, GPIO_V2_LINE_FLAG_INPUT | GPIO_V2_LINE_FLAG_ACTIVE_LOW | GPIO_V2_LINE_FLAG_EDGE_RISING);
  ASSERT_GE(fd, 0) << std::strerror(-fd);
  chip_->set_level(0, false);  // pressed: low is active, so rising as the requester sees it
  auto events = read_events<gpio_v2_line_event>(fd);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].id, GPIO_V2_LINE_EVENT_RISING_EDGE);

  gpio_v2_line_config config{};
  config.flags = GPIO_V2_LINE_FLAG_INPUT | GPIO_V2_LINE_FLAG_ACTIVE_LOW | GPIO_V2_LINE_FLAG_EDGE_FALLING;
  config.num_attrs = 1;
  config.attrs[0].attr.id = GPIO_V2_LINE_ATTR_ID_DEBOUNCE;
  config.attrs[0].attr.debounce_period_us = 5000;
  config.attrs[0].mask = 1;
  ASSERT_EQ(::ioctl(fd, GPIO_V2_LINE_SET_CONFIG_IOCTL, &config), 0) << std::strerror(errno);
  chip_->set_level(0, true);  // released: falling, which the new config asks for
  events = read_events<gpio_v2_line_event>(fd);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].id, GPIO_V2_LINE_EVENT_FALLING_EDGE);
  EXPECT_EQ(events[0].seqno, 2u);

  // The watcher saw the request and the new config, each with the line's info then.
  const auto changes = read_events<gpio_v2_line_info_changed>(chip_fd_);
  ASSERT_EQ(changes.size(), 2u);
  EXPECT_EQ(changes[0].event_type, GPIO_V2_LINE_CHANGED_REQUESTED);
  EXPECT_EQ(changes[0].info.flags & (GPIO_V2_LINE_FLAG_USED | GPIO_V2_LINE_FLAG_EDGE_RISING),
            GPIO_V2_LINE_FLAG_USED | GPIO_V2_LINE_FLAG_EDGE_RISING);
  EXPECT_STREQ(changes[0].info.consumer, "uapi-test");
  EXPECT_EQ(changes[1].event_type, GPIO_V2_LINE_CHANGED_CONFIG);
  EXPECT_TRUE(changes[1].info.flags & GPIO_V2_LINE_FLAG_EDGE_FALLING);
  ASSERT_EQ(changes[1].info.num_attrs, 1u);
  EXPECT_EQ(changes[1].info.attrs[0].id, static_cast<std::uint32_t>(GPIO_V2_LINE_ATTR_ID_DEBOUNCE));
  EXPECT_EQ(changes[1].info.attrs[0].debounce_period_us, 5000u);

  gpio_v2_line_info again{};
  again.offset = 0;
  EXPECT_EQ(::ioctl(chip_fd_, GPIO_V2_GET_LINEINFO_WATCH_IOCTL, &again), -1);
  EXPECT_EQ(errno, EBUSY) << "watched already";
  std::uint32_t offset = 0;
  EXPECT_EQ(::ioctl(chip_fd_, GPIO_GET_LINEINFO_UNWATCH_IOCTL, &offset), 0);
  EXPECT_EQ(::ioctl(chip_fd_, GPIO_GET_LINEINFO_UNWATCH_IOCTL, &offset), -1);
  EXPECT_EQ(errno, EBUSY) << "not watched any more";
}

TEST_F(GpioUapiV2, AFullQueueDropsItsOldestAndTheNumbersShowTheGap) {
  const int fd = request({3}, GPIO_V2_LINE_FLAG_INPUT | kBoth, /*buffer=*/3);  // kfifo: 4
  ASSERT_GE(fd, 0) << std::strerror(-fd);
  for (int i = 0; i < 10; ++i) chip_->set_level(3, i % 2 == 1);  // high to low first: 10 edges
  const auto events = read_events<gpio_v2_line_event>(fd);
  ASSERT_EQ(events.size(), 4u) << "the queue holds 3 rounded up to a power of two";
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(events[i].seqno, 7 + i) << "the newest 4 of 10";
    EXPECT_EQ(events[i].line_seqno, 7 + i);
  }
  EXPECT_EQ(events[3].id, GPIO_V2_LINE_EVENT_RISING_EDGE) << "and the last is where the line is: high";
  EXPECT_EQ(chip_->counters().events_dropped, 6u);
}

TEST_F(GpioUapiV2, BadRequestsGetTheKernelsErrnoAndANewRequestEndsTheOld) {
  EXPECT_EQ(request({}, GPIO_V2_LINE_FLAG_INPUT), -EINVAL) << "no lines";
  EXPECT_EQ(request({4}, GPIO_V2_LINE_FLAG_INPUT), -EINVAL) << "no line 4";
  EXPECT_EQ(request({1, 1}, GPIO_V2_LINE_FLAG_INPUT), -EBUSY) << "a line twice: its second request fails";
  EXPECT_EQ(request({1}, GPIO_V2_LINE_FLAG_EDGE_RISING), -EINVAL) << "edges need an input";
  EXPECT_EQ(request({1}, GPIO_V2_LINE_FLAG_INPUT | GPIO_V2_LINE_FLAG_OUTPUT), -EINVAL) << "both directions";
  EXPECT_EQ(request({1}, GPIO_V2_LINE_FLAG_BIAS_PULL_UP | GPIO_V2_LINE_FLAG_BIAS_PULL_DOWN | GPIO_V2_LINE_FLAG_INPUT),
            -EINVAL)
      << "two biases";
  EXPECT_EQ(request({1}, std::uint64_t{1} << 40), -EINVAL) << "a flag the kernel does not have";
  EXPECT_EQ(request({1}, GPIO_V2_LINE_FLAG_INPUT | GPIO_V2_LINE_FLAG_EVENT_CLOCK_HTE), -EOPNOTSUPP)
      << "no hardware timestamping here";
  EXPECT_EQ(request({1}, GPIO_V2_LINE_FLAG_OUTPUT), -EPERM) << "the buttons are inputs";
  gpio_v2_line_request padded{};
  padded.num_lines = 1;
  padded.config.flags = GPIO_V2_LINE_FLAG_INPUT;
  padded.padding[2] = 7;
  EXPECT_EQ(submit(padded), -EINVAL) << "padding must be zero";

  const int old_fd = request({1}, GPIO_V2_LINE_FLAG_INPUT | kBoth);
  ASSERT_GE(old_fd, 0);
  gpio_v2_line_values values{};
  values.mask = 1;
  EXPECT_EQ(::ioctl(old_fd, GPIO_V2_LINE_SET_VALUES_IOCTL, &values), -1);
  EXPECT_EQ(errno, EPERM) << "an input's value cannot be set";
  gpiohandle_data v1{};
  EXPECT_EQ(::ioctl(old_fd, GPIOHANDLE_GET_LINE_VALUES_IOCTL, &v1), -1);
  EXPECT_EQ(errno, EINVAL) << "a v2 request does not answer v1";
  chip_->set_level(1, false);
  char small[sizeof(gpio_v2_line_event) - 1];
  pollfd p{old_fd, POLLIN, 0};
  ASSERT_EQ(::poll(&p, 1, 1000), 1);
  EXPECT_EQ(::read(old_fd, small, sizeof small), -1);
  EXPECT_EQ(errno, EINVAL) << "a read needs room for one whole event";

  // The emulator cannot see an fd close, so a new request of the line ends the old one.
  const int new_fd = request({1}, GPIO_V2_LINE_FLAG_INPUT | kBoth);
  ASSERT_GE(new_fd, 0);
  EXPECT_EQ(::ioctl(old_fd, GPIO_V2_LINE_GET_VALUES_IOCTL, &values), -1);
  EXPECT_EQ(errno, ENODEV) << "the old request is gone";
  EXPECT_EQ(::ioctl(new_fd, GPIO_V2_LINE_GET_VALUES_IOCTL, &values), 0) << std::strerror(errno);
  EXPECT_EQ(values.bits, 0u) << "line 1 is low";
}

// A bounce reaches the reader whole: the first read after the line turns readable holds
// every edge of the closing bounce (21 for 5 ms at 0.25 ms), stamped at the script's
// times, and none is readable before the last of them is due. (Edge by edge, a script
// thread that woke late mid-bounce let a reader see half a bounce, stamped in the past,
// and judge the level stable before the rest came: extra presses on a loaded machine.)
TEST_F(GpioUapiV2, ABounceIsQueuedWholeWhenItsLastEdgeIsDue) {
  const int fd = request({2}, GPIO_V2_LINE_FLAG_INPUT | kBoth, 256);
  ASSERT_GE(fd, 0) << std::strerror(-fd);
  // Through the chip's lock, as ThreadSanitizer can see: the request's fd was opened on
  // umockdev's thread, and this thread reads it (the other tests set a level first).
  ASSERT_TRUE(chip_->level(2)) << "idle high";
  const TimeNs start = monotonic_ns();
  chip_->play({{/*line=*/2, /*at_ms=*/20, /*hold_ms=*/300, /*bounce_ms=*/5, /*step=*/0.25}});
  const auto first = read_events<gpio_v2_line_event>(fd);
  const TimeNs read_at = monotonic_ns();
  chip_->wait_until_played();
  ASSERT_EQ(first.size(), 21u) << "the closing bounce, whole";
  for (std::size_t k = 1; k < first.size(); ++k) {
    EXPECT_EQ(first[k].timestamp_ns - first[k - 1].timestamp_ns, 250'000u) << "edge " << k;
    EXPECT_NE(first[k].id, first[k - 1].id) << "edges alternate";
  }
  EXPECT_GE(read_at, static_cast<TimeNs>(first.back().timestamp_ns)) << "nothing was readable before its time";
  EXPECT_GE(static_cast<TimeNs>(first.front().timestamp_ns) - start, 20'000'000);
  const auto second = read_events<gpio_v2_line_event>(fd);
  EXPECT_EQ(second.size(), 21u) << "the opening bounce, whole";
}

}  // namespace
}  // namespace arkiosk
