#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <deque>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>

#include "arkiosk/hil_usbip/usbip.hpp"

namespace arkiosk::hil::usbip {

ControlReply ControlReply::stall() { return ControlReply{-EPIPE, {}}; }

struct Server::Impl {
  UsbDevice& device;
  int fd = -1;  // our end of the socket pair; the kernel holds the other
  int port = -1;
  std::filesystem::path vhci;  // empty when serving a socket (tests)
  Server* self = nullptr;
  std::thread thread;

  // Lock order: write_mutex, then mutex. A reply is written with the queue it answers
  // already updated, so a RET_UNLINK can never overtake the RET_SUBMIT of its URB (the
  // kernel drops the connection on a reply whose URB it no longer has).
  std::mutex write_mutex;
  mutable std::mutex mutex;
  struct PendingIn {
    std::uint32_t seqnum;
    std::int32_t length;
  };
  std::array<std::deque<PendingIn>, 16> pending;
  bool up = true;
  std::string end_reason;
  ServerCounters counters;

  Impl(UsbDevice& d, int socket_fd) : device(d), fd(socket_fd) {}

  bool read_all(std::uint8_t* p, std::size_t n) {
    while (n > 0) {
      const ssize_t got = ::recv(fd, p, n, 0);
      if (got == 0) return end("the host closed the connection (unplugged)");
      if (got < 0) {
        if (errno == EINTR) continue;
        return end(std::string("reading from the host: ") + std::strerror(errno));
      }
      p += got;
      n -= std::size_t(got);
    }
    return true;
  }

  // Caller holds write_mutex.
  bool write_all(std::span<const std::uint8_t> bytes) {
    const std::uint8_t* p = bytes.data();
    std::size_t n = bytes.size();
    while (n > 0) {
      const ssize_t sent = ::send(fd, p, n, MSG_NOSIGNAL);
      if (sent < 0) {
        if (errno == EINTR) continue;
        return end(std::string("writing to the host: ") + std::strerror(errno));
      }
      p += sent;
      n -= std::size_t(sent);
    }
    return true;
  }

  bool end(std::string reason) {
    const std::lock_guard lock(mutex);
    if (up) {
      up = false;
      end_reason = std::move(reason);
    }
    return false;
  }

  // Caller holds write_mutex.
  bool reply(std::uint32_t seqnum, std::int32_t status, std::span<const std::uint8_t> data) {
    const auto header = ret_submit_header(seqnum, status, std::int32_t(data.size()));
    return write_all(header) && write_all(data);
  }

  void handle_submit(const Submit& s) {
    std::vector<std::uint8_t> out_data;
    if (s.direction == Direction::out && s.buffer_length > 0) {
      out_data.resize(std::size_t(s.buffer_length));
      if (!read_all(out_data.data(), out_data.size())) return;
    }
    if (s.number_of_packets > 0) {  // isochronous: descriptors follow (no device here uses them yet)
      std::vector<std::uint8_t> iso(std::size_t(s.number_of_packets) * kIsoDescriptorSize);
      if (!read_all(iso.data(), iso.size())) return;
      const std::lock_guard write_lock(write_mutex);
      reply(s.seqnum, -EPIPE, {});
      return;
    }
    if (s.ep == 0) {
      ControlReply r = device.control(s.setup, out_data);
      const std::lock_guard write_lock(write_mutex);
      {
        const std::lock_guard lock(mutex);
        ++counters.control;
        if (r.status != 0) ++counters.stalled;
      }
      if (r.status != 0) {
        reply(s.seqnum, r.status, {});
      } else if (s.setup.is_in()) {
        const std::size_t n = std::min({r.data.size(), std::size_t(s.setup.length), std::size_t(s.buffer_length)});
        reply(s.seqnum, 0, std::span(r.data).first(n));
      } else {
        // An OUT reply carries no data; its actual length says how much was taken.
        const auto header = ret_submit_header(s.seqnum, 0, std::int32_t(out_data.size()));
        write_all(header);
      }
      return;
    }
    if (s.direction == Direction::in) {
      {
        const std::lock_guard lock(mutex);
        pending[s.ep].push_back({s.seqnum, s.buffer_length});
      }
      device.in_token(*self, std::uint8_t(s.ep));
      return;
    }
    const std::int32_t status = device.out(std::uint8_t(s.ep), out_data);
    const std::lock_guard write_lock(write_mutex);
    const auto header = ret_submit_header(s.seqnum, status, status == 0 ? std::int32_t(out_data.size()) : 0);
    write_all(header);
  }

  void handle_unlink(const Unlink& u) {
    const std::lock_guard write_lock(write_mutex);
    std::int32_t status = 0;  // already completed: its RET_SUBMIT went first
    {
      const std::lock_guard lock(mutex);
      for (auto& queue : pending) {
        const auto it = std::find_if(queue.begin(), queue.end(),
                                     [&](const PendingIn& p) { return p.seqnum == u.unlink_seqnum; });
        if (it != queue.end()) {
          queue.erase(it);
          status = -ECONNRESET;
          ++counters.unlinked;
          break;
        }
      }
    }
    write_all(ret_unlink_header(u.seqnum, status));
  }

  void run() {
    std::array<std::uint8_t, kHeaderSize> header{};
    while (read_all(header.data(), header.size())) {
      auto message = parse_command(header);
      if (!message) {
        end(message.error().message);
        break;
      }
      if (const auto* s = std::get_if<Submit>(&*message)) {
        handle_submit(*s);
      } else {
        handle_unlink(std::get<Unlink>(*message));
      }
    }
    ::shutdown(fd, SHUT_RDWR);
  }
};

namespace {

bool write_file(const std::filesystem::path& path, const std::string& text, std::string& error) {
  std::ofstream out(path);
  out << text;
  out.flush();
  if (!out) {
    error = std::strerror(errno);
    return false;
  }
  return true;
}

// vhci_hcd's status file: a header line, then "hub port sta spd dev sockfd local_busid"
// per port; sta 4 (VDEV_ST_NULL) is a free port.
Result<int> free_port(const std::filesystem::path& vhci, Speed speed) {
  std::ifstream in(vhci / "status");
  if (!in)
    return fail(Errc::not_found, "no vhci_hcd at " + vhci.string() + " (load it: modprobe vhci_hcd)");
  const std::string hub = speed == Speed::high || speed == Speed::full || speed == Speed::low ? "hs" : "ss";
  std::string line;
  std::getline(in, line);  // the header
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    std::string h, port, sta;
    if (fields >> h >> port >> sta && h == hub && sta == "004") return std::stoi(port);
  }
  return fail(Errc::device, "vhci_hcd has no free " + hub + " port (" + (vhci / "status").string() + ")");
}

}  // namespace

Server::Server(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {
  impl_->self = this;
  impl_->thread = std::thread([this] { impl_->run(); });
}

Server::~Server() {
  detach();
  ::close(impl_->fd);
}

std::unique_ptr<Server> Server::serve(UsbDevice& device, int socket_fd) {
  return std::unique_ptr<Server>(new Server(std::make_unique<Impl>(device, socket_fd)));
}

Result<std::unique_ptr<Server>> Server::attach(UsbDevice& device, AttachOptions options) {
  int port = options.port;
  if (port < 0) {
    auto found = free_port(options.vhci, device.speed());
    if (!found) return tl::unexpected(found.error());
    port = *found;
  }
  int pair[2];
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, pair) != 0)
    return fail(Errc::io, std::string("socketpair: ") + std::strerror(errno));
  // The kernel looks the descriptor up in this process's table when it reads the line.
  const std::uint32_t devid = (1u << 16) | std::uint32_t(port + 2);
  const std::string line = std::to_string(port) + " " + std::to_string(pair[0]) + " " + std::to_string(devid) +
                           " " + std::to_string(std::uint32_t(device.speed())) + "\n";
  std::string error;
  const bool attached = write_file(options.vhci / "attach", line, error);
  ::close(pair[0]);  // vhci_hcd holds its own reference now
  if (!attached) {
    ::close(pair[1]);
    return fail(Errc::device, "vhci_hcd refused the device on port " + std::to_string(port) + " (" +
                                  (options.vhci / "attach").string() + ": " + error + ")");
  }
  auto impl = std::make_unique<Impl>(device, pair[1]);
  impl->port = port;
  impl->vhci = options.vhci;
  return std::unique_ptr<Server>(new Server(std::move(impl)));
}

bool Server::send_in(std::uint8_t ep, std::span<const std::uint8_t> data, std::int32_t status) {
  if (ep == 0 || ep > 15) return false;
  const std::lock_guard write_lock(impl_->write_mutex);
  Impl::PendingIn urb{};
  {
    const std::lock_guard lock(impl_->mutex);
    if (!impl_->up || impl_->pending[ep].empty()) return false;
    urb = impl_->pending[ep].front();
    impl_->pending[ep].pop_front();
    if (status == 0) {
      ++impl_->counters.in_completed;
    } else {
      ++impl_->counters.stalled;
    }
  }
  const std::size_t n = status == 0 ? std::min(data.size(), std::size_t(urb.length)) : 0;
  impl_->reply(urb.seqnum, status, data.first(n));
  return true;
}

std::int32_t Server::next_in_length(std::uint8_t ep) const {
  if (ep == 0 || ep > 15) return 0;
  const std::lock_guard lock(impl_->mutex);
  return impl_->up && !impl_->pending[ep].empty() ? impl_->pending[ep].front().length : 0;
}

void Server::detach() {
  if (!impl_->thread.joinable()) return;
  if (!impl_->vhci.empty() && connected()) {
    std::string error;
    write_file(impl_->vhci / "detach", std::to_string(impl_->port) + "\n", error);
  }
  impl_->end("detached");
  ::shutdown(impl_->fd, SHUT_RDWR);
  impl_->thread.join();
}

bool Server::connected() const {
  const std::lock_guard lock(impl_->mutex);
  return impl_->up;
}

int Server::port() const { return impl_->port; }

std::string Server::end_reason() const {
  const std::lock_guard lock(impl_->mutex);
  return impl_->end_reason;
}

ServerCounters Server::counters() const {
  const std::lock_guard lock(impl_->mutex);
  return impl_->counters;
}

}  // namespace arkiosk::hil::usbip
