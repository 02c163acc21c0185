#pragma once
// A USB/IP device server for the kernel's own USB stack (hil/vm): it presents an
// emulated USB device to vhci_hcd, the kernel's USB/IP host controller, over a Unix
// socket pair (no network), and answers the URBs that the kernel's drivers submit to it
// (usbhid, uvcvideo, hid-cp2112...). The device's side is a UsbDevice: its control
// requests are answered on the server's thread, its IN endpoints complete the URBs the
// host has queued when it has data, as a real device answers the host's IN tokens.
//
// The wire format (Documentation/usb/usbip_protocol.rst): 48-byte headers whose fields
// are big-endian, except the 8-byte setup packet, which is USB's (little-endian); a
// CMD_SUBMIT for OUT is followed by its data, a RET_SUBMIT for IN by the data read.
#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <variant>
#include <vector>

#include "arkiosk/core/error.hpp"

namespace arkiosk::hil::usbip {

inline constexpr std::size_t kHeaderSize = 48;
inline constexpr std::size_t kIsoDescriptorSize = 16;
// Larger transfers than this in one URB are refused: no device here needs them.
inline constexpr std::int32_t kMaxTransferLength = 1 << 20;

enum class Command : std::uint32_t { submit = 1, unlink = 2, ret_submit = 3, ret_unlink = 4 };
enum class Direction : std::uint32_t { out = 0, in = 1 };
// USB speeds as vhci_hcd's attach file takes them (enum usb_device_speed).
enum class Speed : std::uint32_t { low = 1, full = 2, high = 3 };

struct SetupPacket {
  std::uint8_t request_type = 0;  // bmRequestType: bit 7 IN, bits 5-6 type, 0-4 recipient
  std::uint8_t request = 0;       // bRequest
  std::uint16_t value = 0, index = 0, length = 0;
  bool is_in() const { return (request_type & 0x80u) != 0; }
};

struct Submit {
  std::uint32_t seqnum = 0, devid = 0;
  Direction direction = Direction::out;
  std::uint32_t ep = 0;
  std::uint32_t transfer_flags = 0;
  std::int32_t buffer_length = 0;
  std::int32_t start_frame = 0;
  std::int32_t number_of_packets = 0;  // isochronous packets; 0 (or -1) otherwise
  std::int32_t interval = 0;
  SetupPacket setup;                    // ep 0 only
};

struct Unlink {
  std::uint32_t seqnum = 0, devid = 0;
  Direction direction = Direction::out;
  std::uint32_t ep = 0;
  std::uint32_t unlink_seqnum = 0;  // the CMD_SUBMIT to cancel
};

using Message = std::variant<Submit, Unlink>;

// A command header from the kernel. The error names the field that is wrong.
Result<Message> parse_command(std::span<const std::uint8_t, kHeaderSize> header);
SetupPacket parse_setup(std::span<const std::uint8_t, 8> bytes);
// The reply headers (the data, if any, follows a RET_SUBMIT).
std::array<std::uint8_t, kHeaderSize> ret_submit_header(std::uint32_t seqnum, std::int32_t status,
                                                        std::int32_t actual_length,
                                                        std::int32_t start_frame = 0,
                                                        std::int32_t number_of_packets = 0,
                                                        std::int32_t error_count = 0);
std::array<std::uint8_t, kHeaderSize> ret_unlink_header(std::uint32_t seqnum, std::int32_t status);

// A device's string descriptor `index` from its strings (index 1 the first; 0 is the
// language list, US English): UTF-16LE of ASCII text, or empty where it has none (the
// device stalls the request).
std::vector<std::uint8_t> string_descriptor(std::uint8_t index, std::span<const std::string> strings);

// What a control request gets: a status (0, or -EPIPE for a stall, the device's "no")
// and, for an IN request, the data (cut to the request's wLength by the server).
struct ControlReply {
  std::int32_t status = 0;
  std::vector<std::uint8_t> data;
  static ControlReply stall();
};

class Server;

// The emulated device. control() and in_token() run on the server's thread; a device
// with a thread of its own completes IN transfers through Server::send_in().
class UsbDevice {
 public:
  virtual ~UsbDevice() = default;
  virtual Speed speed() const = 0;
  virtual ControlReply control(const SetupPacket& setup, std::span<const std::uint8_t> out_data) = 0;
  // The host queued an IN transfer on endpoint ep (1..15): answer it now with
  // Server::send_in() if there is data, or later.
  virtual void in_token(Server& server, std::uint8_t ep) = 0;
  // An OUT transfer on endpoint ep: its status (0 accepted, -EPIPE stalled).
  virtual std::int32_t out(std::uint8_t ep, std::span<const std::uint8_t> data) = 0;
};

struct ServerCounters {
  std::uint64_t control = 0;        // control requests answered
  std::uint64_t stalled = 0;        // control requests and transfers answered with a stall
  std::uint64_t in_completed = 0;   // IN transfers completed with data
  std::uint64_t unlinked = 0;       // URBs the host cancelled before they completed
};

struct AttachOptions {
  std::filesystem::path vhci = "/sys/devices/platform/vhci_hcd.0";
  int port = -1;  // -1: the first free port of the speed's hub
};

// One device on one vhci_hcd port, from attach() (the device is plugged in) to
// detach() or destruction (unplugged).
class Server {
 public:
  // Plugs device in. It must outlive the server.
  static Result<std::unique_ptr<Server>> attach(UsbDevice& device, AttachOptions options = {});
  // Serves an already connected socket instead of a vhci_hcd port: the other end plays
  // the kernel (the host-side tests).
  static std::unique_ptr<Server> serve(UsbDevice& device, int socket_fd);
  ~Server();  // detaches
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  // Completes the oldest IN transfer the host has queued on ep with data (or with a
  // status alone: -EPIPE stalls it). False when none is queued, as when a device has
  // a packet ready and no IN token has come.
  bool send_in(std::uint8_t ep, std::span<const std::uint8_t> data, std::int32_t status = 0);
  // The length of the oldest IN transfer the host has queued on ep (what send_in would
  // complete), or 0 when none is queued.
  std::int32_t next_in_length(std::uint8_t ep) const;
  // Unplugs: vhci_hcd's detach, then waits for the server's thread to end.
  void detach();
  // Whether the connection is up (false after detach or when the kernel dropped it).
  bool connected() const;
  int port() const;
  // Why the connection ended, for people; empty while it is up.
  std::string end_reason() const;
  ServerCounters counters() const;

  struct Impl;

 private:
  explicit Server(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace arkiosk::hil::usbip
