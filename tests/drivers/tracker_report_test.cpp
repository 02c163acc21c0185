// The host's report parser against the firmware's own packer (a separate C
// implementation), every single-bit corruption, and each kind of malformed report.
#include "arkiosk/tracker/report.hpp"

#include <random>

#include <gtest/gtest.h>

#include "arkiosk/firmware/tracker.h"

namespace arkiosk::tracker {
namespace {

std::array<akt_receiver_sample, 3> random_samples(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::array<akt_receiver_sample, 3> s{};
  for (auto& r : s) {
    Quat q(u(rng), u(rng), u(rng), u(rng));
    q.normalize();
    if (q.w() < 0) q.coeffs() = -q.coeffs();
    for (int a = 0; a < 3; ++a) r.position[a] = static_cast<std::int32_t>(u(rng) * 300000);
    const double c[4] = {q.w(), q.x(), q.y(), q.z()};
    for (int i = 0; i < 4; ++i) r.quat[i] = static_cast<std::int16_t>(std::lround(c[i] * 16384));
    r.valid = true;
  }
  return s;
}

std::array<std::uint8_t, AKT_POSE_REPORT_SIZE> firmware_pack(
    const std::array<akt_receiver_sample, 3>& s, std::uint16_t seq = 7, std::uint32_t t = 1234,
    std::uint8_t buttons = AKT_BUTTON_POINTER) {
  std::array<std::uint8_t, AKT_POSE_REPORT_SIZE> r{};
  akt_pack_pose_report(r.data(), seq, t, buttons, s.data());
  return r;
}

void reseal(std::array<std::uint8_t, AKT_POSE_REPORT_SIZE>& r) {
  akt_put_u16(r.data() + AKT_POSE_OFF_CRC, akt_crc16(r.data(), AKT_POSE_OFF_CRC));
}

TEST(TrackerReport, FirmwareReportsParseBackWithinTheWireResolution) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 500; ++trial) {
    const auto s = random_samples(rng);
    const auto bytes = firmware_pack(s, static_cast<std::uint16_t>(trial), 1000u * trial);
    const auto report = parse_pose_report(bytes);
    ASSERT_TRUE(report) << report.error().message;
    EXPECT_EQ(report->sequence, trial);
    EXPECT_EQ(report->device_time_us, 1000u * trial);
    EXPECT_TRUE(report->pointer_button);
    EXPECT_FALSE(report->secondary_button);
    for (int r = 0; r < 3; ++r) {
      const ReceiverPose& pose = report->receivers[r];
      EXPECT_TRUE(pose.valid);
      const Vec3 expected = Vec3(s[r].position[0], s[r].position[1], s[r].position[2]) * 1e-5;
      EXPECT_LT((pose.T_tracker_receiver.translation() - expected).norm(), 1e-12);
      const Quat q(s[r].quat[0] / 16384.0, s[r].quat[1] / 16384.0, s[r].quat[2] / 16384.0,
                   s[r].quat[3] / 16384.0);
      EXPECT_LT(angle_between(Quat(pose.T_tracker_receiver.linear()), q.normalized()), 1e-9);
      EXPECT_TRUE(is_rotation(pose.T_tracker_receiver.linear(), 1e-12));
    }
  }
}

TEST(TrackerReport, TheHostPackerMatchesTheFirmwareLayout) {
  // Parsing normalises the Q14 quaternion, so packing it again may move a component by
  // one LSB; every other byte must match the firmware's exactly.
  std::mt19937 rng(4);
  for (int trial = 0; trial < 200; ++trial) {
    const auto s = random_samples(rng);
    const auto firmware = firmware_pack(s, 99, 5555, AKT_BUTTON_SECONDARY);
    const auto parsed = parse_pose_report(firmware);
    ASSERT_TRUE(parsed);
    const auto host = pack_pose_report(*parsed);
    ASSERT_TRUE(parse_pose_report(host)) << "the host's report must carry a valid CRC";
    for (std::size_t i = 0; i < AKT_POSE_OFF_RECEIVERS; ++i) EXPECT_EQ(host[i], firmware[i]) << i;
    for (unsigned r = 0; r < 3; ++r) {
      const std::size_t block = AKT_POSE_OFF_RECEIVERS + r * AKT_RECEIVER_SIZE;
      for (std::size_t i = 0; i < 9; ++i) EXPECT_EQ(host[block + i], firmware[block + i]);
      for (std::size_t c = 0; c < 4; ++c) {
        EXPECT_LE(std::abs(akt_get_i16(host.data() + block + 9 + 2 * c) -
                           akt_get_i16(firmware.data() + block + 9 + 2 * c)),
                  1)
            << "trial " << trial << " receiver " << r << " component " << c;
      }
    }
  }
}

TEST(TrackerReport, EverySingleBitCorruptionIsDetected) {
  std::mt19937 rng(5);
  const auto good = firmware_pack(random_samples(rng));
  ASSERT_TRUE(parse_pose_report(good));
  int detected = 0;
  for (std::size_t byte = 0; byte < good.size(); ++byte) {
    for (int bit = 0; bit < 8; ++bit) {
      auto bad = good;
      bad[byte] ^= static_cast<std::uint8_t>(1u << bit);
      if (!parse_pose_report(bad)) ++detected;
    }
  }
  EXPECT_EQ(detected, 62 * 8);
}

TEST(TrackerReport, EachKindOfMalformedReportHasItsFault) {
  std::mt19937 rng(6);
  const auto good = firmware_pack(random_samples(rng));

  for (std::size_t n : {0u, 1u, 61u, 63u, 64u}) {
    std::vector<std::uint8_t> wrong(good.begin(), good.end());
    wrong.resize(n);
    const auto r = parse_pose_report(wrong);
    ASSERT_FALSE(r) << n;
    EXPECT_EQ(r.error().fault, ReportFault::length);
    EXPECT_NE(r.error().message.find(std::to_string(n) + " bytes"), std::string::npos);
  }

  auto id = good;
  id[0] = AKT_REPORT_INFO;
  reseal(id);
  EXPECT_EQ(parse_pose_report(id).error().fault, ReportFault::report_id);

  auto crc = good;
  crc[30] ^= 0x10;
  EXPECT_EQ(parse_pose_report(crc).error().fault, ReportFault::crc);

  auto reserved = good;
  reserved[AKT_POSE_OFF_FLAGS] |= 0x80;
  reseal(reserved);
  EXPECT_EQ(parse_pose_report(reserved).error().fault, ReportFault::reserved_bits);
  auto buttons = good;
  buttons[AKT_POSE_OFF_BUTTONS] |= 0x10;
  reseal(buttons);
  EXPECT_EQ(parse_pose_report(buttons).error().fault, ReportFault::reserved_bits);

  auto quaternion = good;  // a valid receiver with a half-length quaternion
  std::uint8_t* q = quaternion.data() + AKT_POSE_OFF_RECEIVERS + AKT_RECEIVER_SIZE + 9;
  akt_put_i16(q, 8192);
  akt_put_i16(q + 2, 0);
  akt_put_i16(q + 4, 0);
  akt_put_i16(q + 6, 0);
  reseal(quaternion);
  const auto bad_q = parse_pose_report(quaternion);
  ASSERT_FALSE(bad_q);
  EXPECT_EQ(bad_q.error().fault, ReportFault::quaternion);
  EXPECT_NE(bad_q.error().message.find("receiver object"), std::string::npos);
}

TEST(TrackerReport, AReceiverWithoutAFixIsNotJudgedByItsNumbers) {
  std::array<akt_receiver_sample, 3> s{};  // all zero: no fix, zero quaternions
  const auto r = parse_pose_report(firmware_pack(s));
  ASSERT_TRUE(r) << r.error().message;
  for (const auto& pose : r->receivers) {
    EXPECT_FALSE(pose.valid);
    EXPECT_TRUE(pose.T_tracker_receiver.isApprox(Transform::Identity()));
  }
}

TEST(TrackerReport, OutOfRangeIsReportedNotHidden) {
  std::mt19937 rng(7);
  auto s = random_samples(rng);
  s[2].position[0] = 20'000'000;  // 200 m: beyond the 24-bit range
  const auto r = parse_pose_report(firmware_pack(s));
  ASSERT_TRUE(r);
  EXPECT_FALSE(r->receivers[0].out_of_range);
  EXPECT_TRUE(r->receivers[2].out_of_range);
}

std::array<std::uint8_t, AKT_INFO_REPORT_SIZE> firmware_info(std::uint16_t rate = 1000) {
  akt_hal hal{};
  akt_tracker t{};
  akt_tracker_init(&t, &hal, "AKT-0001", rate);
  std::array<std::uint8_t, AKT_INFO_REPORT_SIZE> b{};
  EXPECT_EQ(akt_tracker_get_feature(&t, AKT_REPORT_INFO, b.data(), b.size()),
            AKT_INFO_REPORT_SIZE);
  return b;
}

TEST(TrackerInfo, TheFirmwaresInfoParsesAndPassesTheHandshake) {
  const auto info = parse_info_report(firmware_info(500));
  ASSERT_TRUE(info) << info.error().message;
  EXPECT_EQ(info->serial, "AKT-0001");
  EXPECT_EQ(info->protocol_version, AKT_PROTOCOL_VERSION);
  EXPECT_EQ(info->rate_hz, 500u);
  EXPECT_EQ(info->receiver_count, 3u);
  EXPECT_TRUE(check_protocol_version(*info));
}

TEST(TrackerInfo, AWrongProtocolVersionIsRefusedNamingBothVersions) {
  auto bytes = firmware_info();
  akt_put_u16(bytes.data() + AKT_INFO_OFF_PROTOCOL, 2);
  const auto info = parse_info_report(bytes);
  ASSERT_TRUE(info);
  const auto verdict = check_protocol_version(*info);
  ASSERT_FALSE(verdict);
  EXPECT_EQ(verdict.error().code, Errc::version);
  EXPECT_NE(verdict.error().message.find("speaks protocol version 2; this arkiosk speaks "
                                         "version 1"),
            std::string::npos)
      << verdict.error().message;
}

TEST(TrackerInfo, MalformedInfoReportsAreRefused) {
  auto bytes = firmware_info();
  EXPECT_FALSE(parse_info_report(std::span(bytes).first(29)));
  auto serial = bytes;
  serial[AKT_INFO_OFF_SERIAL + 2] = 0x07;
  EXPECT_NE(parse_info_report(serial).error().message.find("non-printable"), std::string::npos);
  auto rate = bytes;
  akt_put_u16(rate.data() + AKT_INFO_OFF_RATE, 5000);
  EXPECT_NE(parse_info_report(rate).error().message.find("outside its own range"),
            std::string::npos);
  auto receivers = bytes;
  receivers[AKT_INFO_OFF_RECEIVERS] = 2;
  EXPECT_NE(check_protocol_version(*parse_info_report(receivers)).error().message.find(
                "has 2 receivers"),
            std::string::npos);
}

}  // namespace
}  // namespace arkiosk::tracker
