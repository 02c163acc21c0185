#include <string>

#include "arkiosk/hil_usbip/usbip.hpp"

namespace arkiosk::hil::usbip {
namespace {

std::uint32_t get_be32(std::span<const std::uint8_t> p, std::size_t at) {
  return (std::uint32_t(p[at]) << 24) | (std::uint32_t(p[at + 1]) << 16) |
         (std::uint32_t(p[at + 2]) << 8) | std::uint32_t(p[at + 3]);
}

void put_be32(std::span<std::uint8_t> p, std::size_t at, std::uint32_t v) {
  p[at] = std::uint8_t(v >> 24);
  p[at + 1] = std::uint8_t(v >> 16);
  p[at + 2] = std::uint8_t(v >> 8);
  p[at + 3] = std::uint8_t(v);
}

// usbip_header_basic: command, seqnum, devid, direction, ep; then 28 bytes per command.
constexpr std::size_t kSeqnum = 4, kDevid = 8, kDirection = 12, kEp = 16, kBody = 20;

}  // namespace

SetupPacket parse_setup(std::span<const std::uint8_t, 8> b) {
  SetupPacket s;
  s.request_type = b[0];
  s.request = b[1];
  s.value = std::uint16_t(b[2] | (b[3] << 8));
  s.index = std::uint16_t(b[4] | (b[5] << 8));
  s.length = std::uint16_t(b[6] | (b[7] << 8));
  return s;
}

Result<Message> parse_command(std::span<const std::uint8_t, kHeaderSize> h) {
  const std::uint32_t command = get_be32(h, 0);
  const std::uint32_t direction = get_be32(h, kDirection);
  const std::uint32_t ep = get_be32(h, kEp);
  if (command != std::uint32_t(Command::submit) && command != std::uint32_t(Command::unlink))
    return fail(Errc::parse, "USB/IP header: command " + std::to_string(command) +
                                 " is neither CMD_SUBMIT (1) nor CMD_UNLINK (2)");
  if (direction > 1)
    return fail(Errc::parse, "USB/IP header: direction " + std::to_string(direction) + " is neither 0 (out) nor 1 (in)");
  if (ep > 15) return fail(Errc::parse, "USB/IP header: endpoint " + std::to_string(ep) + " is beyond 15");
  if (command == std::uint32_t(Command::submit)) {
    Submit s;
    s.seqnum = get_be32(h, kSeqnum);
    s.devid = get_be32(h, kDevid);
    s.direction = Direction(direction);
    s.ep = ep;
    s.transfer_flags = get_be32(h, kBody);
    s.buffer_length = std::int32_t(get_be32(h, kBody + 4));
    s.start_frame = std::int32_t(get_be32(h, kBody + 8));
    s.number_of_packets = std::int32_t(get_be32(h, kBody + 12));
    s.interval = std::int32_t(get_be32(h, kBody + 16));
    s.setup = parse_setup(h.subspan<kBody + 20, 8>());
    if (s.buffer_length < 0 || s.buffer_length > kMaxTransferLength)
      return fail(Errc::parse, "USB/IP CMD_SUBMIT " + std::to_string(s.seqnum) + ": transfer length " +
                                   std::to_string(s.buffer_length) + " is outside 0.." +
                                   std::to_string(kMaxTransferLength));
    if (s.number_of_packets < -1 || s.number_of_packets > 1024)
      return fail(Errc::parse, "USB/IP CMD_SUBMIT " + std::to_string(s.seqnum) + ": " +
                                   std::to_string(s.number_of_packets) + " isochronous packets (at most 1024)");
    return Message(s);
  }
  Unlink u;  // the only other command, checked above
  u.seqnum = get_be32(h, kSeqnum);
  u.devid = get_be32(h, kDevid);
  u.direction = Direction(direction);
  u.ep = ep;
  u.unlink_seqnum = get_be32(h, kBody);
  return Message(u);
}

std::array<std::uint8_t, kHeaderSize> ret_submit_header(std::uint32_t seqnum, std::int32_t status,
                                                        std::int32_t actual_length, std::int32_t start_frame,
                                                        std::int32_t number_of_packets,
                                                        std::int32_t error_count) {
  std::array<std::uint8_t, kHeaderSize> h{};
  // devid, direction and ep are zero in a reply: vhci_hcd finds the URB by seqnum.
  put_be32(h, 0, std::uint32_t(Command::ret_submit));
  put_be32(h, kSeqnum, seqnum);
  put_be32(h, kBody, std::uint32_t(status));
  put_be32(h, kBody + 4, std::uint32_t(actual_length));
  put_be32(h, kBody + 8, std::uint32_t(start_frame));
  put_be32(h, kBody + 12, std::uint32_t(number_of_packets));
  put_be32(h, kBody + 16, std::uint32_t(error_count));
  return h;
}

std::array<std::uint8_t, kHeaderSize> ret_unlink_header(std::uint32_t seqnum, std::int32_t status) {
  std::array<std::uint8_t, kHeaderSize> h{};
  put_be32(h, 0, std::uint32_t(Command::ret_unlink));
  put_be32(h, kSeqnum, seqnum);
  put_be32(h, kBody, std::uint32_t(status));
  return h;
}

std::vector<std::uint8_t> string_descriptor(std::uint8_t index, std::span<const std::string> strings) {
  if (index == 0) return {4, 3, 0x09, 0x04};  // English (United States)
  if (index > strings.size()) return {};
  std::vector<std::uint8_t> out = {0, 3};
  for (const char c : strings[index - 1]) out.insert(out.end(), {std::uint8_t(c), 0});
  out[0] = std::uint8_t(out.size());
  return out;
}

}  // namespace arkiosk::hil::usbip
