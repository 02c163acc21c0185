// The USB/IP server and the tracker's USB device, with this test in the kernel's place:
// it writes the CMD_SUBMIT and CMD_UNLINK headers that vhci_hcd writes (laid out by hand
// from Documentation/usb/usbip_protocol.rst: big-endian fields, the setup packet as USB
// sends it) and reads the replies. The VM stage (hil/vm) runs the same server under the
// kernel's real vhci_hcd, usbhid and hidraw.
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <vector>

#include <gtest/gtest.h>

#include "arkiosk/firmware/usb_descriptors.h"
#include "arkiosk/hil/motions.hpp"
#include "arkiosk/hil_usbip/usb_cp2112.hpp"
#include "arkiosk/hil_usbip/usb_tracker.hpp"
#include "arkiosk/protocol/tracker.h"
#include "arkiosk/tracker/report.hpp"

namespace arkiosk::hil::usbip {
namespace {

void put_be32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8) out.push_back(std::uint8_t(v >> shift));
}

std::uint32_t be32(const std::uint8_t* p) {
  return (std::uint32_t(p[0]) << 24) | (std::uint32_t(p[1]) << 16) | (std::uint32_t(p[2]) << 8) | p[3];
}

// A CMD_SUBMIT as vhci_hcd sends it.
std::vector<std::uint8_t> cmd_submit(std::uint32_t seqnum, std::uint32_t direction, std::uint32_t ep,
                                     std::uint32_t length, std::array<std::uint8_t, 8> setup = {},
                                     std::int32_t packets = 0) {
  std::vector<std::uint8_t> h;
  put_be32(h, 1);  // USBIP_CMD_SUBMIT
  put_be32(h, seqnum);
  put_be32(h, 0x00010002);  // devid: bus 1, device 2
  put_be32(h, direction);
  put_be32(h, ep);
  put_be32(h, 0);  // transfer_flags
  put_be32(h, length);
  put_be32(h, 0);  // start_frame
  put_be32(h, std::uint32_t(packets));
  put_be32(h, 1);  // interval
  h.insert(h.end(), setup.begin(), setup.end());
  return h;
}

std::vector<std::uint8_t> cmd_unlink(std::uint32_t seqnum, std::uint32_t victim) {
  std::vector<std::uint8_t> h;
  put_be32(h, 2);  // USBIP_CMD_UNLINK
  put_be32(h, seqnum);
  put_be32(h, 0x00010002);
  put_be32(h, 0);
  put_be32(h, 1);
  put_be32(h, victim);
  h.resize(48, 0);
  return h;
}

struct Reply {
  std::uint32_t command = 0, seqnum = 0;
  std::int32_t status = 0, actual_length = 0;
  std::vector<std::uint8_t> data;
};

class FakeVhci : public ::testing::Test {
 protected:
  void SetUp() override {
    int pair[2];
    ASSERT_EQ(::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, pair), 0);
    kernel_ = pair[0];
    device_end_ = pair[1];
  }
  void TearDown() override {
    if (tracker_) tracker_->power_off();  // its loop offers reports to the server
    server_.reset();
    ::close(kernel_);
  }
  void start(UsbTrackerOptions options = {}) {
    tracker_ = std::make_unique<UsbTracker>(motion_from(pivot_demo), options);
    server_ = Server::serve(*tracker_, device_end_);
  }
  void start_cp2112() {
    cp2112_ = std::make_unique<UsbCp2112>();
    server_ = Server::serve(*cp2112_, device_end_);
  }
  void send(const std::vector<std::uint8_t>& bytes) {
    ASSERT_EQ(::send(kernel_, bytes.data(), bytes.size(), MSG_NOSIGNAL), ssize_t(bytes.size()));
  }
  bool recv_all(std::uint8_t* p, std::size_t n) {
    while (n > 0) {
      const ssize_t got = ::recv(kernel_, p, n, 0);
      if (got <= 0) return false;
      p += got;
      n -= std::size_t(got);
    }
    return true;
  }
  // The next reply; IN data follows a RET_SUBMIT (this test's transfers are all IN).
  Reply next(bool with_data = true) {
    std::array<std::uint8_t, 48> h{};
    Reply r;
    if (!recv_all(h.data(), h.size())) {
      ADD_FAILURE() << "the server closed the connection";
      return r;
    }
    r.command = be32(&h[0]);
    r.seqnum = be32(&h[4]);
    r.status = std::int32_t(be32(&h[20]));
    r.actual_length = std::int32_t(be32(&h[24]));
    if (r.command == 3 && with_data && r.actual_length > 0) {
      r.data.resize(std::size_t(r.actual_length));
      EXPECT_TRUE(recv_all(r.data.data(), r.data.size()));
    }
    return r;
  }
  Reply control_in(std::uint32_t seqnum, std::array<std::uint8_t, 8> setup) {
    const std::uint32_t length = std::uint32_t(setup[6] | (setup[7] << 8));
    send(cmd_submit(seqnum, 1, 0, length, setup));
    Reply r = next();
    EXPECT_EQ(r.command, 3u);
    EXPECT_EQ(r.seqnum, seqnum);
    return r;
  }
  // A control OUT transfer: the data follows the CMD_SUBMIT; the reply has none.
  Reply control_out(std::uint32_t seqnum, std::array<std::uint8_t, 8> setup, std::vector<std::uint8_t> data) {
    setup[6] = std::uint8_t(data.size());
    setup[7] = 0;
    auto bytes = cmd_submit(seqnum, 0, 0, std::uint32_t(data.size()), setup);
    bytes.insert(bytes.end(), data.begin(), data.end());
    send(bytes);
    Reply r = next(false);
    EXPECT_EQ(r.command, 3u);
    EXPECT_EQ(r.seqnum, seqnum);
    return r;
  }

  int kernel_ = -1, device_end_ = -1;
  std::unique_ptr<UsbCp2112> cp2112_;
  std::unique_ptr<UsbTracker> tracker_;
  std::unique_ptr<Server> server_;
};

TEST(UsbipProtocol, ACommandHeaderIsReadBigEndianAndItsSetupPacketLittleEndian) {
  const auto bytes = cmd_submit(0x01020304, 1, 0, 18, {0x80, 0x06, 0x00, 0x01, 0x00, 0x00, 0x12, 0x00});
  ASSERT_EQ(bytes.size(), kHeaderSize);
  auto m = parse_command(std::span<const std::uint8_t, kHeaderSize>(bytes.data(), kHeaderSize));
  ASSERT_TRUE(m) << m.error().message;
  const auto& s = std::get<Submit>(*m);
  EXPECT_EQ(s.seqnum, 0x01020304u);
  EXPECT_EQ(s.devid, 0x00010002u);
  EXPECT_EQ(s.direction, Direction::in);
  EXPECT_EQ(s.buffer_length, 18);
  EXPECT_EQ(s.interval, 1);
  EXPECT_EQ(s.setup.request_type, 0x80);
  EXPECT_EQ(s.setup.request, 0x06);
  EXPECT_EQ(s.setup.value, 0x0100);  // device descriptor, index 0
  EXPECT_EQ(s.setup.length, 18);

  const auto reply = ret_submit_header(0x0A0B0C0D, -32, 7);
  EXPECT_EQ(be32(&reply[0]), 3u);
  EXPECT_EQ(be32(&reply[4]), 0x0A0B0C0Du);
  EXPECT_EQ(std::int32_t(be32(&reply[20])), -32);
  EXPECT_EQ(be32(&reply[24]), 7u);
  const auto unlinked = ret_unlink_header(9, -ECONNRESET);
  EXPECT_EQ(be32(&unlinked[0]), 4u);
  EXPECT_EQ(std::int32_t(be32(&unlinked[20])), -ECONNRESET);
}

TEST(UsbipProtocol, AHeaderThatIsNotACommandIsRefusedNamingTheField) {
  auto bytes = cmd_submit(1, 1, 0, 0);
  bytes[3] = 7;  // command 7
  auto m = parse_command(std::span<const std::uint8_t, kHeaderSize>(bytes.data(), kHeaderSize));
  ASSERT_FALSE(m);
  EXPECT_NE(m.error().message.find("command 7"), std::string::npos) << m.error().message;
  bytes = cmd_submit(1, 2, 0, 0);
  m = parse_command(std::span<const std::uint8_t, kHeaderSize>(bytes.data(), kHeaderSize));
  ASSERT_FALSE(m);
  EXPECT_NE(m.error().message.find("direction 2"), std::string::npos) << m.error().message;
  bytes = cmd_submit(1, 1, 16, 0);
  m = parse_command(std::span<const std::uint8_t, kHeaderSize>(bytes.data(), kHeaderSize));
  ASSERT_FALSE(m);
  EXPECT_NE(m.error().message.find("endpoint 16"), std::string::npos) << m.error().message;
  bytes = cmd_submit(1, 1, 1, 0x7FFFFFFF);
  m = parse_command(std::span<const std::uint8_t, kHeaderSize>(bytes.data(), kHeaderSize));
  ASSERT_FALSE(m);
  EXPECT_NE(m.error().message.find("transfer length 2147483647"), std::string::npos) << m.error().message;
}

TEST_F(FakeVhci, EnumerationGetsTheFirmwaresDescriptorsAndStallsWhatAFullSpeedDeviceLacks) {
  start();
  std::size_t n = 0;
  const std::uint8_t* device = akt_usb_device_descriptor(&n);
  // The kernel asks for 64 bytes first; an 18-byte descriptor answers with 18.
  Reply r = control_in(1, {0x80, 0x06, 0x00, 0x01, 0x00, 0x00, 0x40, 0x00});
  ASSERT_EQ(r.status, 0);
  ASSERT_EQ(r.data.size(), 18u);
  EXPECT_EQ(std::vector<std::uint8_t>(device, device + n), r.data);
  EXPECT_EQ(r.data[8] | (r.data[9] << 8), AKT_USB_VID);
  EXPECT_EQ(r.data[10] | (r.data[11] << 8), AKT_USB_PID);

  r = control_in(2, {0x80, 0x06, 0x00, 0x06, 0x00, 0x00, 0x0A, 0x00});  // device qualifier
  EXPECT_EQ(r.status, -EPIPE);
  EXPECT_TRUE(r.data.empty());

  r = control_in(3, {0x80, 0x06, 0x00, 0x02, 0x00, 0x00, 0x09, 0x00});  // config, first 9 bytes
  ASSERT_EQ(r.data.size(), 9u);
  const unsigned total = r.data[2] | (r.data[3] << 8);
  r = control_in(4, {0x80, 0x06, 0x00, 0x02, 0x00, 0x00, std::uint8_t(total), 0x00});
  ASSERT_EQ(r.data.size(), total);
  // Interface 0 is HID; endpoint 0x81 is interrupt IN, 64 bytes, every 1 ms.
  EXPECT_EQ(r.data[9 + 5], 0x03);
  const std::uint8_t* endpoint = r.data.data() + total - 7;
  EXPECT_EQ(endpoint[2], 0x81);
  EXPECT_EQ(endpoint[3], 0x03);
  EXPECT_EQ(endpoint[4] | (endpoint[5] << 8), 64);
  EXPECT_EQ(endpoint[6], 1);
  // The HID descriptor gives the report descriptor's length, and the report
  // descriptor is the protocol header's.
  const std::uint8_t* hid = r.data.data() + 18;
  std::size_t report_length = 0;
  const std::uint8_t* report = akt_report_descriptor(&report_length);
  EXPECT_EQ(hid[1], 0x21);
  EXPECT_EQ(std::size_t(hid[7] | (hid[8] << 8)), report_length);
  r = control_in(5, {0x81, 0x06, 0x00, 0x22, 0x00, 0x00, std::uint8_t(report_length + 64), 0x00});
  EXPECT_EQ(r.data, std::vector<std::uint8_t>(report, report + report_length));

  r = control_in(6, {0x80, 0x06, 0x03, 0x03, 0x09, 0x04, 0xFF, 0x00});  // serial string
  ASSERT_EQ(r.data.size(), 2u + 2u * 16u);
  std::string serial;
  for (std::size_t i = 2; i < r.data.size(); i += 2) serial += char(r.data[i]);
  EXPECT_EQ(serial, "AKT-USBIP-000001");
}

TEST_F(FakeVhci, FeatureReportsReachTheFirmwareAndInterruptTransfersCarryItsReportsInSequence) {
  start();
  tracker_->power_on(*server_);
  // GET_REPORT(feature, INFO) through the control endpoint.
  Reply r = control_in(1, {0xA1, 0x01, AKT_REPORT_INFO, 0x03, 0x00, 0x00, AKT_INFO_REPORT_SIZE, 0x00});
  ASSERT_EQ(r.status, 0);
  auto info = tracker::parse_info_report(r.data);
  ASSERT_TRUE(info) << info.error().message;
  EXPECT_EQ(info->serial, "AKT-USBIP-000001");
  EXPECT_EQ(info->rate_hz, 1000u);
  // An unknown feature report is the device's "no": a stall.
  r = control_in(2, {0xA1, 0x01, 0x09, 0x03, 0x00, 0x00, 0x10, 0x00});
  EXPECT_EQ(r.status, -EPIPE);

  // Interrupt IN transfers, one at a time as usbhid keeps one queued: each carries a
  // pose report that the host's parser accepts, in sequence.
  std::optional<std::uint16_t> last;
  for (std::uint32_t seqnum = 10; seqnum < 60; ++seqnum) {
    send(cmd_submit(seqnum, 1, 1, 64));
    r = next();
    ASSERT_EQ(r.command, 3u);
    ASSERT_EQ(r.seqnum, seqnum);
    ASSERT_EQ(r.status, 0);
    ASSERT_EQ(r.data.size(), std::size_t(AKT_POSE_REPORT_SIZE));
    auto pose = tracker::parse_pose_report(r.data);
    ASSERT_TRUE(pose);
    if (last) {
      // A report that fell due while no transfer was queued was refused by the
      // firmware and used its number, as on the MCU; most follow one another.
      EXPECT_GT(std::uint16_t(pose->sequence - *last), 0u);
    }
    last = pose->sequence;
  }
  EXPECT_GE(tracker_->counters().delivered, 50u);
}

// The requests hid-cp2112 (Linux 6.1) makes, laid out as AN495 gives the CP2112's
// feature reports (the report ID first, GET_REPORT 0xA1 0x01 / SET_REPORT 0x21 0x09,
// wValue = 0x03 << 8 | ID): its probe reads the version and the SMBus configuration and
// writes it back; a line made an input is read by GET 0x03; an output is set by 0x04.
TEST_F(FakeVhci, TheCp2112AnswersTheKernelDriversGpioRequestsAsAn495LaysThemOut) {
  start_cp2112();
  Reply r = control_in(1, {0x80, 0x06, 0x00, 0x01, 0x00, 0x00, 18, 0x00});
  ASSERT_EQ(r.data.size(), 18u);
  EXPECT_EQ(r.data[8] | (r.data[9] << 8), 0x10c4);  // idVendor, little-endian
  EXPECT_EQ(r.data[10] | (r.data[11] << 8), 0xea90);
  r = control_in(2, {0xA1, 0x01, 0x05, 0x03, 0x00, 0x00, 3, 0x00});
  EXPECT_EQ(r.data, (std::vector<std::uint8_t>{0x05, 0x0C, 0x03}));  // part number 0x0C
  r = control_in(3, {0xA1, 0x01, 0x06, 0x03, 0x00, 0x00, 14, 0x00});
  ASSERT_EQ(r.data.size(), 14u);
  EXPECT_EQ(r.data[0], 0x06);
  r.data[12] = 0x00, r.data[13] = 0x01;  // retry_time 1, as the driver writes it
  EXPECT_EQ(control_out(4, {0x21, 0x09, 0x06, 0x03, 0x00, 0x00, 0, 0}, r.data).status, 0);

  // GPIO.2 an input (direction bit clear), pulled up: a pressed button pulls it low.
  r = control_in(5, {0xA1, 0x01, 0x02, 0x03, 0x00, 0x00, 5, 0x00});
  ASSERT_EQ(r.data.size(), 5u);
  EXPECT_EQ(control_out(6, {0x21, 0x09, 0x02, 0x03, 0x00, 0x00, 0, 0}, {0x02, 0x00, 0x00, 0x00, 0x00}).status, 0);
  r = control_in(7, {0xA1, 0x01, 0x03, 0x03, 0x00, 0x00, 2, 0x00});
  EXPECT_EQ(r.data, (std::vector<std::uint8_t>{0x03, 0xFF}));
  cp2112_->set_input(2, false);
  r = control_in(8, {0xA1, 0x01, 0x03, 0x03, 0x00, 0x00, 2, 0x00});
  EXPECT_EQ(r.data, (std::vector<std::uint8_t>{0x03, 0xFB}));

  // GPIO.5 an output driven low: the level read is the latch, not the input.
  EXPECT_EQ(control_out(9, {0x21, 0x09, 0x02, 0x03, 0x00, 0x00, 0, 0}, {0x02, 0x20, 0x20, 0x00, 0x00}).status, 0);
  EXPECT_EQ(control_out(10, {0x21, 0x09, 0x04, 0x03, 0x00, 0x00, 0, 0}, {0x04, 0x00, 0x20}).status, 0);
  EXPECT_FALSE(cp2112_->level(5));
  EXPECT_TRUE(cp2112_->level(4));
  r = control_in(11, {0xA1, 0x01, 0x03, 0x03, 0x00, 0x00, 2, 0x00});
  EXPECT_EQ(r.data, (std::vector<std::uint8_t>{0x03, 0xDB}));

  // A set with the wrong length, and an SMBus report it does not emulate: stalls, counted.
  EXPECT_EQ(control_out(12, {0x21, 0x09, 0x04, 0x03, 0x00, 0x00, 0, 0}, {0x04, 0x00}).status, -EPIPE);
  EXPECT_EQ(control_in(13, {0xA1, 0x01, 0x10, 0x03, 0x00, 0x00, 64, 0x00}).status, -EPIPE);
  const auto c = cp2112_->counters();
  EXPECT_EQ(c.level_reads, 3u);
  EXPECT_EQ(c.config_writes, 2u);
  EXPECT_EQ(c.latch_writes, 1u);
  EXPECT_EQ(c.refused, 2u);
  EXPECT_EQ(cp2112_->take_level_reads().size(), 3u);
  EXPECT_TRUE(cp2112_->take_level_reads().empty());
}

TEST_F(FakeVhci, AnUnlinkedTransferIsAnsweredOnceWithConnReset) {
  UsbTrackerOptions slow;
  slow.rate_hz = 1;  // one report a second: a second transfer stays queued
  start(slow);
  tracker_->power_on(*server_);
  send(cmd_submit(1, 1, 1, 64));
  Reply r = next();
  ASSERT_EQ(r.seqnum, 1u);
  EXPECT_EQ(r.status, 0);
  send(cmd_submit(2, 1, 1, 64));
  send(cmd_unlink(3, 2));
  r = next(false);
  EXPECT_EQ(r.command, 4u);  // RET_UNLINK, and no RET_SUBMIT for transfer 2 before it
  EXPECT_EQ(r.seqnum, 3u);
  EXPECT_EQ(r.status, -ECONNRESET);
  EXPECT_EQ(server_->counters().unlinked, 1u);
  // Unlinking what has completed already says 0.
  send(cmd_unlink(4, 1));
  r = next(false);
  EXPECT_EQ(r.command, 4u);
  EXPECT_EQ(r.status, 0);
}

TEST_F(FakeVhci, AHeaderThatIsNotUsbipEndsTheConnectionWithTheReason) {
  start();
  std::vector<std::uint8_t> junk(48, 0xEE);
  send(junk);
  std::uint8_t byte = 0;
  EXPECT_EQ(::recv(kernel_, &byte, 1, 0), 0) << "the server should have closed its end";
  EXPECT_FALSE(server_->connected());
  EXPECT_NE(server_->end_reason().find("is neither CMD_SUBMIT (1) nor CMD_UNLINK (2)"), std::string::npos)
      << server_->end_reason();
}

}  // namespace
}  // namespace arkiosk::hil::usbip
