#include "arkiosk/core/file.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace arkiosk {

Result<std::string> read_file(const std::filesystem::path& path) {
  const auto os_error = [&](const char* what) {
    return fail(errno == ENOENT ? Errc::not_found : Errc::io,
                path.string() + ": " + what + ": " + std::strerror(errno));
  };
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return os_error("cannot open");
  struct stat info {};
  if (::fstat(fd, &info) != 0) {
    const auto error = os_error("cannot stat");
    ::close(fd);
    return error;
  }
  if (!S_ISREG(info.st_mode)) {
    ::close(fd);
    return fail(Errc::invalid_argument, path.string() + ": is not a regular file");
  }
  std::string text;
  char buffer[65536];
  for (;;) {
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const auto error = os_error("read failed");
      ::close(fd);
      return error;
    }
    if (n == 0) break;
    text.append(buffer, static_cast<std::size_t>(n));
  }
  ::close(fd);
  return text;
}

Status require_private(const std::filesystem::path& path, std::string_view what) {
  struct stat info {};
  if (::stat(path.c_str(), &info) != 0) {
    return fail(errno == ENOENT ? Errc::not_found : Errc::io,
                std::string(what) + " " + path.string() + ": cannot stat: " + std::strerror(errno));
  }
  char mode[8];
  std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(info.st_mode & 07777));
  if (info.st_mode & S_IWOTH) {
    return fail(Errc::permission, std::string(what) + " " + path.string() + " is writable by every user (mode " +
                                      mode + "); refused: make it writable by its owner only (chmod o-w)");
  }
  const uid_t me = ::geteuid();
  if (info.st_uid != 0 && info.st_uid != me) {
    return fail(Errc::permission, std::string(what) + " " + path.string() + " is owned by uid " +
                                      std::to_string(info.st_uid) + "; refused: it must belong to root or to uid " +
                                      std::to_string(me) + ", which runs arkiosk");
  }
  return {};
}

namespace {

Error os_failure(const std::string& what, const std::filesystem::path& path) {
  return {Errc::io, what + " " + path.string() + ": " + std::strerror(errno)};
}

Status write_all(int fd, std::string_view bytes, const std::filesystem::path& path) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return tl::unexpected(os_failure("cannot write", path));
    done += static_cast<std::size_t>(n);
  }
  return {};
}

Status fsync_directory(const std::filesystem::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return tl::unexpected(os_failure("cannot open directory", dir));
  const int rc = ::fsync(fd);
  const int saved = errno;
  ::close(fd);
  errno = saved;
  if (rc != 0) return tl::unexpected(os_failure("cannot fsync directory", dir));
  return {};
}

}  // namespace

Status write_file_atomically(const std::filesystem::path& path, std::string_view bytes,
                             const std::filesystem::path& temp_asked) {
  const std::filesystem::path temp =
      temp_asked.empty() ? std::filesystem::path(path.string() + ".tmp-" + std::to_string(::getpid())) : temp_asked;
  const int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) return tl::unexpected(os_failure("cannot create", temp));
  Status written = write_all(fd, bytes, temp);
  if (written && ::fsync(fd) != 0) written = tl::unexpected(os_failure("cannot fsync", temp));
  if (::close(fd) != 0 && written) written = tl::unexpected(os_failure("cannot close", temp));
  if (written && ::rename(temp.c_str(), path.c_str()) != 0)
    written = tl::unexpected(os_failure("cannot rename into place", path));
  if (!written) {
    ::unlink(temp.c_str());  // the old file is untouched
    return written;
  }
  const std::filesystem::path dir = path.parent_path().empty() ? std::filesystem::path(".") : path.parent_path();
  return fsync_directory(dir);
}

}  // namespace arkiosk
