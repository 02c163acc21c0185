// The USB/IP server and the tracker's USB device, with this test in the kernel's place:
// it writes the CMD_SUBMIT and CMD_UNLINK headers that vhci_hcd writes (laid out by hand
// from Documentation/usb/usbip_protocol.rst: big-endian fields, the setup packet as USB
// sends it) and reads the replies. The VM stage (hil/vm) runs the same server under the
// kernel's real vhci_hcd, usbhid and hidraw.
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "arkiosk/firmware/usb_descriptors.h"
#include "arkiosk/hil/motions.hpp"
#include "arkiosk/hil_usbip/usb_cp2112.hpp"
#include "arkiosk/hil_usbip/usb_tracker.hpp"
#include "arkiosk/hil_usbip/usb_uvc_camera.hpp"
#include "arkiosk/hil_usbip/webcam_pictures.hpp"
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
    if (camera_) camera_->power_off();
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
  void start_camera(FrameSupplier frames) {
    camera_ = std::make_unique<UsbUvcCamera>(UsbUvcCameraOptions{std::move(frames), 30.0, "AKC-TEST-1"});
    server_ = Server::serve(*camera_, device_end_);
    camera_->power_on(*server_);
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
  std::unique_ptr<UsbUvcCamera> camera_;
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

// The UVC camera's configuration, walked descriptor by descriptor as uvcvideo parses it
// (UVC 1.1 tables 3-3 to 3-19, USB 2.0 9.6): every length adds up, and the class-specific
// totals cover what they say.
TEST(UvcCameraDescriptors, EveryLengthAddsUpAndTheTotalsCoverTheirDescriptors) {
  const std::vector<std::uint8_t> d = uvc_configuration_descriptor();
  ASSERT_GE(d.size(), 9u);
  EXPECT_EQ(std::size_t(d[2] | (d[3] << 8)), d.size());
  std::vector<std::pair<int, int>> kinds;  // (bDescriptorType, subtype for class-specific ones)
  std::size_t vc_header = 0, vs_header = 0, after_vc = 0, after_vs = 0;
  for (std::size_t at = 0; at < d.size();) {
    ASSERT_GE(d[at], 2) << "a descriptor of length " << int(d[at]) << " at " << at;
    ASSERT_LE(at + d[at], d.size());
    const int type = d[at + 1], subtype = type == 0x24 ? d[at + 2] : 0;
    kinds.emplace_back(type, subtype);
    if (type == 4 && d[at + 6] == 1) vc_header = at + 9;  // after the control interface: its header
    if (type == 4 && d[at + 6] == 2) {
      vs_header = at + 9;
      after_vc = at;  // the control interface's class descriptors end at the streaming interface
    }
    if (type == 5) after_vs = at;  // the streaming endpoint follows its class descriptors
    at += d[at];
  }
  ASSERT_NE(vc_header, 0u);
  ASSERT_NE(vs_header, 0u);
  EXPECT_EQ(std::size_t(d[vc_header + 5] | (d[vc_header + 6] << 8)), after_vc - vc_header);
  EXPECT_EQ(std::size_t(d[vs_header + 4] | (d[vs_header + 5] << 8)), after_vs - vs_header);
  EXPECT_EQ(d[vc_header + 3] | (d[vc_header + 4] << 8), 0x0110) << "UVC 1.1";
  const std::vector<std::pair<int, int>> expected = {
      {2, 0}, {11, 0}, {4, 0}, {0x24, 1}, {0x24, 2}, {0x24, 3},           // IAD, control: header, camera, output
      {4, 0}, {0x24, 1},                                                   // streaming: input header
      {0x24, 4}, {0x24, 5}, {0x24, 5}, {0x24, 0x0D},                      // YUY2, two frames, colour
      {0x24, 6}, {0x24, 7}, {0x24, 7}, {0x24, 0x0D},                      // MJPEG, two frames, colour
      {0x24, 4}, {0x24, 5}, {0x24, 5}, {0x24, 0x0D}, {5, 0}};             // NV12, two frames, colour; bulk IN
  EXPECT_EQ(kinds, expected);
  // Each uncompressed format's GUID and bits a pixel, and its frames' dwMaxVideoFrameBufferSize
  // (what uvcvideo gives V4L2 as sizeimage): the exact frame size.
  std::vector<std::string> guids;
  std::vector<std::uint32_t> frame_bytes;
  for (std::size_t at = 0; at < d.size(); at += d[at]) {
    if (d[at + 1] != 0x24) continue;
    if (d[at + 2] == 4) guids.push_back(std::string(d.begin() + std::ptrdiff_t(at + 5), d.begin() + std::ptrdiff_t(at + 9)) +
                                        "/" + std::to_string(d[at + 21]));
    if (d[at + 2] == 5)
      frame_bytes.push_back(std::uint32_t(d[at + 17] | (d[at + 18] << 8) | (d[at + 19] << 16) | (d[at + 20] << 24)));
  }
  EXPECT_EQ(guids, (std::vector<std::string>{"YUY2/16", "NV12/12"}));
  EXPECT_EQ(frame_bytes, (std::vector<std::uint32_t>{640 * 480 * 2, 1280 * 720 * 2, 640 * 480 * 3 / 2, 1280 * 720 * 3 / 2}));
}

// Probe and commit as uvcvideo does them, then the stream: a frame reassembled from
// its bulk payloads is byte for byte what the camera was given, each payload's header
// carries the frame's FID and the last one EOF, and the next frame flips the FID.
TEST_F(FakeVhci, TheUvcCameraNegotiatesByProbeAndCommitAndStreamsWholeFramesInPayloads) {
  std::vector<std::uint8_t> picture(40'000);
  for (std::size_t i = 0; i < picture.size(); ++i) picture[i] = std::uint8_t(i * 7 + i / 300);
  std::vector<std::pair<int, int>> asked;
  std::mutex asked_mutex;
  start_camera([&](UvcFormat format, UvcFrameSize size, std::uint64_t) {
    const std::lock_guard lock(asked_mutex);
    asked.emplace_back(int(format), size.width);
    return picture;
  });
  Reply r = control_in(1, {0x80, 0x06, 0x00, 0x01, 0x00, 0x00, 18, 0x00});
  ASSERT_EQ(r.data.size(), 18u);
  EXPECT_EQ((std::vector<int>{r.data[4], r.data[5], r.data[6]}), (std::vector<int>{0xEF, 0x02, 0x01}))
      << "the interface association class triple";
  EXPECT_EQ(control_out(2, {0x00, 0x09, 0x01, 0x00, 0x00, 0x00, 0, 0}, {}).status, 0);  // SET_CONFIGURATION 1

  r = control_in(3, {0xA1, 0x87, 0x00, 0x01, 0x01, 0x00, 34, 0x00});  // GET_DEF probe, interface 1
  ASSERT_EQ(r.data.size(), 34u);
  EXPECT_EQ(r.data[2], 1) << "YUYV by default";
  EXPECT_EQ(r.data[3], 1) << "640x480 by default";
  // Probe MJPEG 1280x720 asking for 60 fps: the camera keeps its 30.
  std::vector<std::uint8_t> probe = r.data;
  probe[2] = 2, probe[3] = 2;
  probe[4] = 0x0A, probe[5] = 0x8B, probe[6] = 0x02, probe[7] = 0x00;  // 166666 (60 fps)
  EXPECT_EQ(control_out(4, {0x21, 0x01, 0x00, 0x01, 0x01, 0x00, 0, 0}, probe).status, 0);
  r = control_in(5, {0xA1, 0x81, 0x00, 0x01, 0x01, 0x00, 34, 0x00});  // GET_CUR probe
  ASSERT_EQ(r.data.size(), 34u);
  const auto u32 = [&](std::size_t at) {
    return std::uint32_t(r.data[at] | (r.data[at + 1] << 8) | (r.data[at + 2] << 16) | (r.data[at + 3] << 24));
  };
  EXPECT_EQ(r.data[2], 2);
  EXPECT_EQ(r.data[3], 2);
  EXPECT_EQ(u32(4), 333'333u) << "30 fps in 100 ns units";
  EXPECT_EQ(u32(18), 1280u * 720u * 2u) << "dwMaxVideoFrameSize";
  EXPECT_EQ(u32(22), 16'384u) << "dwMaxPayloadTransferSize: one bulk transfer";
  // An unknown control selector and a request it has no answer to: stalls.
  EXPECT_EQ(control_in(6, {0xA1, 0x81, 0x00, 0x05, 0x01, 0x00, 34, 0x00}).status, -EPIPE);
  EXPECT_EQ(camera_->counters().frames_sent, 0u) << "nothing streams before the commit";

  probe = r.data;
  EXPECT_EQ(control_out(7, {0x21, 0x01, 0x00, 0x02, 0x01, 0x00, 0, 0}, probe).status, 0);  // SET_CUR commit
  std::uint32_t seq = 100;
  const auto next_frame = [&](std::uint8_t& fid) {
    std::vector<std::uint8_t> frame;
    for (int payload = 0; payload < 10; ++payload) {
      send(cmd_submit(seq, 1, 1, 16'384));
      Reply p = next();
      EXPECT_EQ(p.seqnum, seq++);
      EXPECT_EQ(p.status, 0);
      if (p.data.size() < 2) {
        ADD_FAILURE() << "a payload without its header";
        break;
      }
      EXPECT_EQ(p.data[0], 2) << "a 2-byte header";
      EXPECT_TRUE(p.data[1] & 0x80) << "EOH";
      if (payload == 0) fid = p.data[1] & 1;
      EXPECT_EQ(p.data[1] & 1, fid) << "one FID for the whole frame";
      frame.insert(frame.end(), p.data.begin() + 2, p.data.end());
      if (p.data[1] & 0x02) return frame;  // EOF
    }
    ADD_FAILURE() << "no EOF within 10 payloads";
    return frame;
  };
  std::uint8_t fid1 = 0, fid2 = 0;
  EXPECT_EQ(next_frame(fid1), picture);
  EXPECT_EQ(next_frame(fid2), picture);
  EXPECT_NE(fid1, fid2) << "the FID flips from one frame to the next";
  UsbUvcCameraCounters c = camera_->counters();
  EXPECT_EQ(c.frames_sent, 2u);
  EXPECT_EQ(c.payloads, 6u) << "40000 bytes in payloads of 16382";
  EXPECT_TRUE(c.streaming);
  EXPECT_EQ(c.format, UvcFormat::mjpeg);
  EXPECT_EQ(c.size.width, 1280);
  {
    const std::lock_guard lock(asked_mutex);
    EXPECT_EQ(asked.front(), (std::pair<int, int>{2, 1280}));
  }

  // CLEAR_FEATURE(ENDPOINT_HALT) on 0x81, as uvcvideo stops a bulk stream: a transfer
  // queued after it stays queued (its unlink finds it pending).
  EXPECT_EQ(control_out(8, {0x02, 0x01, 0x00, 0x00, 0x81, 0x00, 0, 0}, {}).status, 0);
  EXPECT_FALSE(camera_->counters().streaming);
  send(cmd_submit(seq, 1, 1, 16'384));
  std::this_thread::sleep_for(std::chrono::milliseconds(150));  // four frame times
  send(cmd_unlink(seq + 1, seq));
  r = next(false);
  EXPECT_EQ(r.command, 4u) << "RET_UNLINK first: no payload was sent after the stop";
  EXPECT_EQ(r.status, -ECONNRESET);
}

// Transfers shorter than a payload, as uvcvideo makes when it has to halve them: each
// payload spans several, its header only in the first, and one that ends exactly at a
// transfer's end while shorter than dwMaxPayloadTransferSize is ended by a zero-length
// transfer (uvcvideo ends a payload at a short transfer or at that size). Reassembled
// as uvcvideo does, the frame is the picture.
TEST_F(FakeVhci, AUvcPayloadSpansShortTransfersAndOneEndingOnABoundaryIsEndedByAZeroLengthOne) {
  std::vector<std::uint8_t> picture(2 * 16'382 + 8'190);  // the last payload: 8192 bytes, two transfers
  for (std::size_t i = 0; i < picture.size(); ++i) picture[i] = std::uint8_t(i * 13 + i / 500);
  start_camera([&](UvcFormat, UvcFrameSize, std::uint64_t) { return picture; });
  EXPECT_EQ(control_out(1, {0x00, 0x09, 0x01, 0x00, 0x00, 0x00, 0, 0}, {}).status, 0);
  std::vector<std::uint8_t> probe = control_in(2, {0xA1, 0x87, 0x00, 0x01, 0x01, 0x00, 34, 0x00}).data;
  ASSERT_EQ(probe.size(), 34u);
  probe[2] = 2;  // MJPEG 640x480
  EXPECT_EQ(control_out(3, {0x21, 0x01, 0x00, 0x02, 0x01, 0x00, 0, 0}, probe).status, 0);  // commit
  std::vector<std::uint8_t> frame;
  std::vector<std::size_t> payload_sizes;
  std::size_t payload_size = 0, zero_length = 0;
  bool eof = false, payload_eof = false;
  for (std::uint32_t seq = 10; seq < 40 && !eof; ++seq) {
    send(cmd_submit(seq, 1, 1, 4'096));
    const Reply r = next();
    ASSERT_EQ(r.status, 0);
    std::size_t at = 0;
    if (payload_size == 0 && !r.data.empty()) {  // a payload starts: its header
      ASSERT_EQ(r.data[0], 2);
      payload_eof = r.data[1] & 0x02;
      at = 2;
    }
    if (r.data.empty()) ++zero_length;
    frame.insert(frame.end(), r.data.begin() + std::ptrdiff_t(at), r.data.end());
    payload_size += r.data.size();
    if (r.data.size() < 4'096 || payload_size >= 16'384) {  // uvcvideo's end of a payload
      payload_sizes.push_back(payload_size);
      payload_size = 0;
      eof = payload_eof;  // the frame ends with the payload that says so
    }
  }
  EXPECT_EQ(frame, picture);
  EXPECT_EQ(payload_sizes, (std::vector<std::size_t>{16'384, 16'384, 8'192}));
  EXPECT_EQ(zero_length, 1u) << "the third payload fills its second transfer exactly";
  EXPECT_EQ(camera_->counters().frames_sent, 1u);
}

// The emulated webcam's YUYV against BT.601's equations worked by hand.
TEST(WebcamPictures, YuyvIsBt601LimitedRangeWithEachBlocksChroma) {
  // Two by two pixels: white, black, pure red, pure blue.
  const std::uint8_t rgb[] = {255, 255, 255, 0, 0, 0, 255, 0, 0, 0, 0, 255};
  const std::vector<std::uint8_t> yuyv = rgb_to_yuyv(rgb, 2, 2);
  ASSERT_EQ(yuyv.size(), 8u);
  EXPECT_EQ(yuyv[0], 235) << "white's Y";
  EXPECT_EQ(yuyv[2], 16) << "black's Y";
  EXPECT_EQ(yuyv[4], 81) << "red's Y: 16 + 65.481";
  EXPECT_EQ(yuyv[6], 41) << "blue's Y: 16 + 24.966";
  // The block's mean colour (127.5, 63.75, 127.5):
  // Cb 128 + (-37.797 x 127.5 - 74.203 x 63.75 + 112 x 127.5) / 255 = 146.55
  EXPECT_EQ(yuyv[1], 147);
  // Cr 128 + (112 x 127.5 - 93.786 x 63.75 - 18.214 x 127.5) / 255 = 151.45
  EXPECT_EQ(yuyv[3], 151);
  EXPECT_EQ(yuyv[5], yuyv[1]) << "both rows share the block's chroma";
  EXPECT_EQ(yuyv[7], yuyv[3]);
}

// NV12 from the same samples: the luma rows as they were, then one Cb Cr pair for each
// 2x2 block.
TEST(WebcamPictures, Nv12HasTheYuyvLumaAndOneChromaPairForEachBlock) {
  // Four by two pixels: two blocks, each its own colour.
  const std::uint8_t rgb[] = {255, 255, 255, 0, 0, 0, 0, 255, 0, 0, 255, 0,
                              255, 0, 0, 0, 0, 255, 0, 255, 0, 0, 255, 0};
  const std::vector<std::uint8_t> yuyv = rgb_to_yuyv(rgb, 4, 2);
  const std::vector<std::uint8_t> nv12 = yuyv_to_nv12(yuyv, 4, 2);
  ASSERT_EQ(nv12.size(), 12u);
  for (std::size_t i = 0; i < 8; ++i) EXPECT_EQ(nv12[i], yuyv[i * 2]) << "luma " << i;
  EXPECT_EQ(nv12[0], 235) << "white's Y";
  EXPECT_EQ(nv12[8], 147) << "the first block's Cb";
  EXPECT_EQ(nv12[9], 151) << "the first block's Cr";
  // Pure green (0, 255, 0): Cb 128 - 74.203 = 53.8, Cr 128 - 93.786 = 34.2.
  EXPECT_EQ(nv12[10], 54);
  EXPECT_EQ(nv12[11], 34);
}

}  // namespace
}  // namespace arkiosk::hil::usbip
