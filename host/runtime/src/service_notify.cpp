#include "arkiosk/runtime/runtime.hpp"

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

namespace arkiosk::runtime {
namespace {

std::optional<TimeNs> watchdog_from_environment() {
  const char* usec = std::getenv("WATCHDOG_USEC");
  if (usec == nullptr) return std::nullopt;
  if (const char* pid = std::getenv("WATCHDOG_PID"); pid != nullptr && std::atol(pid) != ::getpid())
    return std::nullopt;  // meant for another process (a wrapper's parent)
  // Digits only (strtoull would take "-1"), and at most a day: systemd sends neither
  // more nor anything else.
  if (*usec < '0' || *usec > '9') return std::nullopt;
  char* end = nullptr;
  const unsigned long long us = std::strtoull(usec, &end, 10);
  if (*end != '\0' || us == 0 || us > 86'400'000'000ull) return std::nullopt;
  return static_cast<TimeNs>(us) * 1000;
}

// The socket address NOTIFY_SOCKET names, and its length.
bool address_of(const std::string& name, sockaddr_un& out, socklen_t& length) {
  std::memset(&out, 0, sizeof out);
  out.sun_family = AF_UNIX;
  // A path needs room for its terminator; an abstract name does not have one.
  if (name.size() > sizeof out.sun_path || (name[0] != '@' && name.size() == sizeof out.sun_path)) return false;
  std::memcpy(out.sun_path, name.data(), name.size());
  if (name[0] == '@') out.sun_path[0] = '\0';  // abstract: no terminator counted
  length = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + name.size() + (name[0] == '@' ? 0 : 1));
  return true;
}

}  // namespace

Result<ServiceNotifier> ServiceNotifier::from_environment() {
  ServiceNotifier notifier;
  const char* socket_name = std::getenv("NOTIFY_SOCKET");
  if (socket_name == nullptr || socket_name[0] == '\0') return notifier;
  const std::string name = socket_name;
  if (name[0] != '/' && name[0] != '@')
    return fail(Errc::invalid_argument, "NOTIFY_SOCKET=" + name + ": not a socket path or an @abstract name");
  sockaddr_un address{};
  socklen_t length = 0;
  if (!address_of(name, address, length))
    return fail(Errc::invalid_argument, "NOTIFY_SOCKET=" + name + ": longer than a socket address holds");
  const int fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return fail(Errc::io, std::string("service notification: socket: ") + std::strerror(errno));
  // Connected once, so a send is one syscall with nothing to resolve.
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&address), length) != 0) {
    const int e = errno;
    ::close(fd);
    return fail(Errc::io, "NOTIFY_SOCKET=" + name + ": " + std::strerror(e));
  }
  notifier.fd_ = fd;
  notifier.address_ = name;
  notifier.watchdog_ns_ = watchdog_from_environment();
  return notifier;
}

ServiceNotifier::~ServiceNotifier() {
  if (fd_ >= 0) ::close(fd_);
}

ServiceNotifier::ServiceNotifier(ServiceNotifier&& other) noexcept
    : fd_(other.fd_), address_(std::move(other.address_)), watchdog_ns_(other.watchdog_ns_) {
  other.fd_ = -1;
}

ServiceNotifier& ServiceNotifier::operator=(ServiceNotifier&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = other.fd_;
    address_ = std::move(other.address_);
    watchdog_ns_ = other.watchdog_ns_;
    other.fd_ = -1;
  }
  return *this;
}

Status ServiceNotifier::send(std::string_view message) const {
  if (fd_ < 0) return {};
  // Never blocks the render loop: with systemd's queue full the message is dropped.
  if (::send(fd_, message.data(), message.size(), MSG_NOSIGNAL | MSG_DONTWAIT) !=
      static_cast<ssize_t>(message.size()))
    return fail(Errc::io, "NOTIFY_SOCKET=" + address_ + ": " + std::strerror(errno));
  return {};
}

LoopWatchdog::Decision LoopWatchdog::check(TimeNs now, std::optional<std::uint64_t> realtime_ticks) {
  if (last_check_ns_ != 0 && now - last_check_ns_ < period_ns_) return Decision::not_due;
  last_check_ns_ = now;
  // A loop that has just started (or restarted with a new count) has no previous count.
  const bool stalled = realtime_ticks && last_ticks_ && *realtime_ticks == *last_ticks_;
  last_ticks_ = realtime_ticks;
  withholding_ = stalled;
  if (stalled) {
    ++withheld_;
    return Decision::withhold;
  }
  ++fed_;
  return Decision::feed;
}

}  // namespace arkiosk::runtime
