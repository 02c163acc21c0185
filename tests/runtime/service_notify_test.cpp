// The sd_notify side of the appliance against a datagram socket of the test's own, as
// systemd's would be: what arrives is what systemd would read.
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "arkiosk/runtime/runtime.hpp"

namespace arkiosk::runtime {
namespace {

// A bound SOCK_DGRAM socket standing in for systemd's notify socket.
class FakeNotifySocket {
 public:
  explicit FakeNotifySocket(const std::string& name) : name_(name) {
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::memcpy(a.sun_path, name.data(), name.size());
    auto length = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + name.size() + 1);
    if (name[0] == '@') {
      a.sun_path[0] = '\0';
      --length;
    }
    EXPECT_EQ(::bind(fd_, reinterpret_cast<sockaddr*>(&a), length), 0) << std::strerror(errno);
    timeval timeout{1, 0};
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  }
  ~FakeNotifySocket() {
    ::close(fd_);
    if (name_[0] == '/') std::filesystem::remove(name_);
  }
  std::string receive() {
    char buffer[4096];
    const ssize_t n = ::recv(fd_, buffer, sizeof buffer, 0);
    return n < 0 ? std::string("(nothing)") : std::string(buffer, std::size_t(n));
  }

 private:
  std::string name_;
  int fd_ = -1;
};

struct Environment {
  Environment(const char* socket, const char* usec, const char* pid) {
    set("NOTIFY_SOCKET", socket);
    set("WATCHDOG_USEC", usec);
    set("WATCHDOG_PID", pid);
  }
  ~Environment() {
    ::unsetenv("NOTIFY_SOCKET");
    ::unsetenv("WATCHDOG_USEC");
    ::unsetenv("WATCHDOG_PID");
  }
  static void set(const char* key, const char* value) {
    if (value) ::setenv(key, value, 1); else ::unsetenv(key);
  }
};

std::string socket_path(const char* tag) {
  return (std::filesystem::temp_directory_path() / ("arkiosk-notify-" + std::to_string(::getpid()) + tag)).string();
}

TEST(ServiceNotifier, WithoutNotifySocketItIsDisabledAndSendsNothing) {
  const Environment env(nullptr, "5000000", nullptr);
  auto notifier = ServiceNotifier::from_environment();
  ASSERT_TRUE(notifier) << notifier.error().message;
  EXPECT_FALSE(notifier->enabled());
  EXPECT_TRUE(notifier->send("READY=1"));
  EXPECT_FALSE(notifier->watchdog_interval());
}

TEST(ServiceNotifier, SendsEachMessageAsOneDatagramToAPathSocket) {
  const std::string path = socket_path("-path");
  FakeNotifySocket systemd(path);
  const std::string pid = std::to_string(::getpid());
  const Environment env(path.c_str(), "4000000", pid.c_str());
  auto notifier = ServiceNotifier::from_environment();
  ASSERT_TRUE(notifier) << notifier.error().message;
  EXPECT_TRUE(notifier->enabled());
  ASSERT_TRUE(notifier->watchdog_interval());
  EXPECT_EQ(*notifier->watchdog_interval(), 4'000'000'000);
  ASSERT_TRUE(notifier->send("READY=1\nSTATUS=running"));
  ASSERT_TRUE(notifier->send("WATCHDOG=1"));
  EXPECT_EQ(systemd.receive(), "READY=1\nSTATUS=running");
  EXPECT_EQ(systemd.receive(), "WATCHDOG=1");
}

TEST(ServiceNotifier, ReachesAnAbstractSocket) {
  const std::string name = "@arkiosk-notify-" + std::to_string(::getpid());
  FakeNotifySocket systemd(name);
  const Environment env(name.c_str(), nullptr, nullptr);
  auto notifier = ServiceNotifier::from_environment();
  ASSERT_TRUE(notifier) << notifier.error().message;
  ASSERT_TRUE(notifier->send("STOPPING=1"));
  EXPECT_EQ(systemd.receive(), "STOPPING=1");
  EXPECT_FALSE(notifier->watchdog_interval());
}

TEST(ServiceNotifier, AWatchdogMeantForAnotherProcessIsNotOurs) {
  const std::string path = socket_path("-pid");
  FakeNotifySocket systemd(path);
  const std::string other = std::to_string(::getpid() + 1);
  const Environment env(path.c_str(), "4000000", other.c_str());
  auto notifier = ServiceNotifier::from_environment();
  ASSERT_TRUE(notifier);
  EXPECT_FALSE(notifier->watchdog_interval());
}

TEST(ServiceNotifier, AWatchdogIntervalThatIsNotAPositiveCountIsIgnored) {
  const std::string path = socket_path("-usec");
  FakeNotifySocket systemd(path);
  for (const char* usec : {"-1", "abc", "", "0", "5s", "99999999999999999999"}) {
    const Environment env(path.c_str(), usec, nullptr);
    auto notifier = ServiceNotifier::from_environment();
    ASSERT_TRUE(notifier) << notifier.error().message;
    EXPECT_FALSE(notifier->watchdog_interval()) << "WATCHDOG_USEC=" << usec;
  }
}

TEST(ServiceNotifier, BadSocketNamesAreRefusedNamingThem) {
  {
    const Environment env("relative/socket", nullptr, nullptr);
    const auto notifier = ServiceNotifier::from_environment();
    ASSERT_FALSE(notifier);
    EXPECT_NE(notifier.error().message.find("NOTIFY_SOCKET=relative/socket"), std::string::npos);
  }
  {
    const std::string long_name = "/" + std::string(200, 'x');
    const Environment env(long_name.c_str(), nullptr, nullptr);
    const auto notifier = ServiceNotifier::from_environment();
    ASSERT_FALSE(notifier);
    EXPECT_NE(notifier.error().message.find("longer than a socket address"), std::string::npos);
  }
  {
    const Environment env("/nonexistent/arkiosk/notify", nullptr, nullptr);
    const auto notifier = ServiceNotifier::from_environment();
    ASSERT_FALSE(notifier);
    EXPECT_NE(notifier.error().message.find("No such file or directory"), std::string::npos)
        << notifier.error().message;
  }
}

TEST(LoopWatchdog, FeedsAtHalfTheIntervalWhileTheRealtimeLoopTicks) {
  LoopWatchdog w(1'000'000'000);  // 1 s: a feed every 0.5 s
  using D = LoopWatchdog::Decision;
  EXPECT_EQ(w.check(1'000'000'000, 10), D::feed);
  EXPECT_EQ(w.check(1'400'000'000, 400), D::not_due);
  EXPECT_EQ(w.check(1'500'000'000, 510), D::feed);
  EXPECT_EQ(w.check(2'000'000'000, 1010), D::feed);
  // The loop stops ticking: the next due check withholds, and so does every one after.
  EXPECT_FALSE(w.withholding());
  EXPECT_EQ(w.check(2'500'000'000, 1010), D::withhold);
  EXPECT_EQ(w.check(3'000'000'000, 1010), D::withhold);
  EXPECT_TRUE(w.withholding());
  EXPECT_EQ(w.check(3'200'000'000, 1010), D::not_due);
  EXPECT_TRUE(w.withholding()) << "a check not yet due changes nothing";
  EXPECT_EQ(w.check(3'500'000'000, 1500), D::feed);
  EXPECT_FALSE(w.withholding()) << "ticking again, it is fed again";
  EXPECT_EQ(w.fed(), 4u);
  EXPECT_EQ(w.withheld(), 2u);
}

TEST(LoopWatchdog, WithoutARealtimeLoopTheRenderLoopAloneFeedsIt) {
  LoopWatchdog w(1'000'000'000);
  using D = LoopWatchdog::Decision;
  EXPECT_EQ(w.check(1'000'000'000, std::nullopt), D::feed);
  EXPECT_EQ(w.check(1'600'000'000, std::nullopt), D::feed);
  // A loop that starts (calibration loaded) has no previous count to compare with.
  EXPECT_EQ(w.check(2'200'000'000, 0), D::feed);
  EXPECT_EQ(w.check(2'800'000'000, 0), D::withhold);
}

}  // namespace
}  // namespace arkiosk::runtime
