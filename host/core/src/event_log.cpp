#include "arkiosk/core/event_log.hpp"

#include <atomic>
#include <cerrno>
#include <cstring>
#include <memory>
#include <mutex>
#include <string>
#include <utility>

#include <fcntl.h>
#include <sys/stat.h>
#include <spdlog/sinks/base_sink.h>
#include <unistd.h>

#include "arkiosk/core/file.hpp"
#include "arkiosk/core/log.hpp"
#include "arkiosk/core/time.hpp"

namespace arkiosk {
namespace {

struct Stream {
  std::mutex mutex;
  int fd = -1;
  std::string path;
  std::shared_ptr<spdlog::sinks::sink> errors;  // the log's errors, mirrored
};

Stream& stream() {
  static Stream s;
  return s;
}

std::atomic<bool> is_open{false};

// Says on stderr, not through the log (which may be what is writing), that the stream
// stopped; once, since the stream is closed after it.
void report_stopped(const std::string& path, int error) {
  const std::string line = "arkiosk: events: cannot write " + path + ": " + std::strerror(error) +
                           "; the event stream stops here\n";
  [[maybe_unused]] const ssize_t n = ::write(STDERR_FILENO, line.data(), line.size());
}

// The log's errors as "error" events.
class ErrorEvents final : public spdlog::sinks::base_sink<std::mutex> {
 protected:
  void sink_it_(const spdlog::details::log_msg& msg) override {
    emit_event("error", {{"module", std::string(msg.logger_name.data(), msg.logger_name.size())},
                         {"message", std::string(msg.payload.data(), msg.payload.size())}});
  }
  void flush_() override {}
};

}  // namespace

Status open_events(const std::filesystem::path& path) {
  close_events();
  // A FIFO or a socket would block the render loop while its reader is slow, and kill the
  // process (SIGPIPE) once it goes: a file, or a character device such as /dev/null.
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode) && !S_ISCHR(st.st_mode)) {
    return fail(Errc::io, "--events " + path.string() + ": not a file (a FIFO or socket would stall the appliance " +
                              "when its reader stops); give a file");
  }
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) {
    return fail(Errc::io, "--events " + path.string() + ": cannot create it: " + std::strerror(errno));
  }
  Stream& s = stream();
  {
    const std::lock_guard lock(s.mutex);
    s.fd = fd;
    s.path = path.string();
    s.errors = std::make_shared<ErrorEvents>();
    s.errors->set_level(spdlog::level::err);
  }
  is_open = true;
  add_log_sink(s.errors);
  return {};
}

bool events_open() { return is_open; }

namespace {
// Writes one event's line; the caller holds the stream's lock.
void write_locked(Stream& s, const nlohmann::ordered_json& event) {
  // Invalid UTF-8 in a message (a device's name) is replaced, never thrown.
  std::string line = event.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  line += '\n';
  std::size_t done = 0;
  while (done < line.size()) {
    const ssize_t n = ::write(s.fd, line.data() + done, line.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      // A full disk: a stream with holes would mislead its reader, so it ends here (its
      // last line may be cut short; readers drop a line without its newline).
      report_stopped(s.path, n < 0 ? errno : ENOSPC);
      ::close(s.fd);
      s.fd = -1;
      is_open = false;
      return;
    }
    done += static_cast<std::size_t>(n);
  }
}
}  // namespace

void emit_event(std::string_view type, const nlohmann::json& fields) {
  if (!is_open) return;
  Stream& s = stream();
  const std::lock_guard lock(s.mutex);
  if (s.fd < 0) return;
  // t_ns and type first, for the eye; the time taken under the lock, so lines are in time order.
  nlohmann::ordered_json event = {{"t_ns", monotonic_ns()}, {"type", type}};
  if (fields.is_object())
    for (const auto& field : fields.items()) event[field.key()] = field.value();
  write_locked(s, event);
}

Status forward_events(const std::filesystem::path& path, const nlohmann::json& extra) {
  if (!is_open) return {};
  auto text = read_file(path);
  if (!text) return tl::unexpected(text.error());
  Stream& s = stream();
  const std::lock_guard lock(s.mutex);
  std::size_t start = 0;
  for (std::size_t end = text->find('\n'); end != std::string::npos && s.fd >= 0;
       start = end + 1, end = text->find('\n', start)) {
    auto event = nlohmann::ordered_json::parse(std::string_view(*text).substr(start, end - start), nullptr, false);
    if (!event.is_object() || !event.contains("t_ns") || !event.contains("type")) continue;
    if (extra.is_object())
      for (const auto& field : extra.items()) event[field.key()] = field.value();
    write_locked(s, event);
  }
  return {};
}

void close_events() {
  Stream& s = stream();
  std::shared_ptr<spdlog::sinks::sink> errors;
  {
    const std::lock_guard lock(s.mutex);
    is_open = false;
    if (s.fd >= 0) ::close(s.fd);
    s.fd = -1;
    errors = std::move(s.errors);
  }
  if (errors) remove_log_sink(errors);
}

}  // namespace arkiosk
