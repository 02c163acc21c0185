// The operating-system side of the shared camera that both ends use: the futex the
// reader sleeps on, and whether the writer's process still runs.
#include "shared_frames_channel.hpp"

#include <cerrno>
#include <climits>
#include <fstream>
#include <string>

#include <linux/futex.h>
#include <signal.h>
#include <sys/syscall.h>
#include <unistd.h>

namespace arkiosk::camera {

std::string default_shared_camera_name() { return "/arkiosk-cam-" + std::to_string(::getpid()); }

namespace detail {

void wait_for_wake(std::byte* base, std::uint32_t seen, TimeNs timeout_ns) {
  if (timeout_ns <= 0) return;
  const timespec timeout{static_cast<time_t>(timeout_ns / 1'000'000'000), static_cast<long>(timeout_ns % 1'000'000'000)};
  // Returns at once if the word is no longer `seen` (a frame came in between); EINTR
  // and ETIMEDOUT need nothing either: the caller looks again.
  ::syscall(SYS_futex, base + at::wake, FUTEX_WAIT, seen, &timeout, nullptr, 0);
}

void wake_all(std::byte* base) { ::syscall(SYS_futex, base + at::wake, FUTEX_WAKE, INT_MAX, nullptr, nullptr, 0); }

bool process_alive(std::int32_t pid) {
  if (pid <= 0) return false;
  if (::kill(pid, 0) != 0 && errno == ESRCH) return false;  // EPERM: it exists, as another user
  // A killed writer that its parent has not reaped yet is a zombie: gone all the same.
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  if (!std::getline(stat, line)) return ::kill(pid, 0) == 0 || errno == EPERM;  // no /proc, or just gone
  const auto paren = line.rfind(')');          // the name in parentheses may hold spaces
  return paren == std::string::npos || paren + 2 >= line.size() || line[paren + 2] != 'Z';
}

}  // namespace detail
}  // namespace arkiosk::camera
