#include "arkiosk/tracker/report.hpp"

#include <cmath>

#include "arkiosk/protocol/tracker.h"

namespace arkiosk::tracker {
namespace {

constexpr double kMetresPerCount = AKT_POSITION_UNIT_UM * 1e-6;
// A Q14 quaternion of a real rotation has |q| = 1 to within rounding (4 components of
// +-0.5 LSB: well under 1e-3). Anything further off is not a rotation.
constexpr double kQuaternionTolerance = 2e-3;

tl::unexpected<ParseFailure> reject(ReportFault fault, std::string message) {
  return tl::unexpected(ParseFailure{fault, std::move(message)});
}

}  // namespace

std::string_view to_string(Receiver r) {
  switch (r) {
    case Receiver::camera: return "camera";
    case Receiver::object: return "object";
    case Receiver::pointer: return "pointer";
  }
  return "unknown";
}

std::string_view to_string(ReportFault fault) {
  switch (fault) {
    case ReportFault::length: return "length";
    case ReportFault::report_id: return "report_id";
    case ReportFault::crc: return "crc";
    case ReportFault::reserved_bits: return "reserved_bits";
    case ReportFault::quaternion: return "quaternion";
    case ReportFault::count_: break;
  }
  return "unknown";
}

tl::expected<PoseReport, ParseFailure> parse_pose_report(std::span<const std::uint8_t> b) {
  if (b.size() != AKT_POSE_REPORT_SIZE) {
    return reject(ReportFault::length, "pose report has " + std::to_string(b.size()) +
                                           " bytes; expected " +
                                           std::to_string(AKT_POSE_REPORT_SIZE));
  }
  if (b[AKT_POSE_OFF_ID] != AKT_REPORT_POSE) {
    return reject(ReportFault::report_id,
                  "report ID " + std::to_string(b[0]) + " is not a pose report (1)");
  }
  const std::uint16_t crc = akt_get_u16(b.data() + AKT_POSE_OFF_CRC);
  const std::uint16_t expected = akt_crc16(b.data(), AKT_POSE_OFF_CRC);
  if (crc != expected) {
    return reject(ReportFault::crc, "pose report CRC " + std::to_string(crc) +
                                        " does not match its bytes (" +
                                        std::to_string(expected) + ")");
  }
  const std::uint8_t flags = b[AKT_POSE_OFF_FLAGS];
  const std::uint8_t buttons = b[AKT_POSE_OFF_BUTTONS];
  if ((flags & ~AKT_FLAG_MASK) != 0 || (buttons & ~AKT_BUTTON_MASK) != 0) {
    return reject(ReportFault::reserved_bits, "pose report sets reserved bits (flags " +
                                                  std::to_string(flags) + ", buttons " +
                                                  std::to_string(buttons) + ")");
  }

  PoseReport report;
  report.sequence = akt_get_u16(b.data() + AKT_POSE_OFF_SEQUENCE);
  report.device_time_us = akt_get_u32(b.data() + AKT_POSE_OFF_TIME_US);
  report.pointer_button = (buttons & AKT_BUTTON_POINTER) != 0;
  report.secondary_button = (buttons & AKT_BUTTON_SECONDARY) != 0;
  for (unsigned r = 0; r < kReceiverCount; ++r) {
    const std::uint8_t* block = b.data() + AKT_POSE_OFF_RECEIVERS + r * AKT_RECEIVER_SIZE;
    ReceiverPose& pose = report.receivers[r];
    pose.valid = (flags & AKT_FLAG_VALID(r)) != 0;
    pose.out_of_range = (flags & AKT_FLAG_OUT_OF_RANGE(r)) != 0;
    const Vec3 position(akt_get_i24(block), akt_get_i24(block + 3), akt_get_i24(block + 6));
    const Quat q(akt_get_i16(block + 9) / double(AKT_QUAT_ONE),
                 akt_get_i16(block + 11) / double(AKT_QUAT_ONE),
                 akt_get_i16(block + 13) / double(AKT_QUAT_ONE),
                 akt_get_i16(block + 15) / double(AKT_QUAT_ONE));
    if (!pose.valid) continue;  // no fix: the numbers mean nothing, the pose stays identity
    if (std::abs(q.norm() - 1.0) > kQuaternionTolerance) {
      return reject(ReportFault::quaternion,
                    "receiver " + std::string(to_string(Receiver(r))) +
                        " has a quaternion of length " + std::to_string(q.norm()) +
                        "; a rotation needs 1");
    }
    pose.T_tracker_receiver = make_transform(q.normalized(), position * kMetresPerCount);
  }
  return report;
}

std::array<std::uint8_t, 62> pack_pose_report(const PoseReport& report) {
  static_assert(AKT_POSE_REPORT_SIZE == 62);
  std::array<std::uint8_t, 62> b{};
  b[AKT_POSE_OFF_ID] = AKT_REPORT_POSE;
  akt_put_u16(b.data() + AKT_POSE_OFF_SEQUENCE, report.sequence);
  akt_put_u32(b.data() + AKT_POSE_OFF_TIME_US, report.device_time_us);
  b[AKT_POSE_OFF_BUTTONS] = static_cast<std::uint8_t>(
      (report.pointer_button ? AKT_BUTTON_POINTER : 0u) |
      (report.secondary_button ? AKT_BUTTON_SECONDARY : 0u));
  std::uint8_t flags = 0;
  for (unsigned r = 0; r < kReceiverCount; ++r) {
    const ReceiverPose& pose = report.receivers[r];
    std::uint8_t* block = b.data() + AKT_POSE_OFF_RECEIVERS + r * AKT_RECEIVER_SIZE;
    bool clamped = false;
    for (int axis = 0; axis < 3; ++axis) {
      double counts = std::round(pose.T_tracker_receiver.translation()[axis] / kMetresPerCount);
      if (!(counts >= AKT_POSITION_MIN && counts <= AKT_POSITION_MAX)) {  // NaN too
        counts = counts < 0 ? AKT_POSITION_MIN : AKT_POSITION_MAX;
        clamped = true;
      }
      akt_put_i24(block + 3 * axis, static_cast<std::int32_t>(counts));
    }
    Quat q(pose.T_tracker_receiver.linear());
    if (q.w() < 0) q.coeffs() = -q.coeffs();  // one hemisphere: w >= 0
    const double c[4] = {q.w(), q.x(), q.y(), q.z()};
    for (int i = 0; i < 4; ++i)
      akt_put_i16(block + 9 + 2 * i, static_cast<std::int16_t>(std::lround(c[i] * AKT_QUAT_ONE)));
    if (pose.valid) flags |= AKT_FLAG_VALID(r);
    if (pose.out_of_range || clamped) flags |= AKT_FLAG_OUT_OF_RANGE(r);
  }
  b[AKT_POSE_OFF_FLAGS] = flags;
  akt_put_u16(b.data() + AKT_POSE_OFF_CRC, akt_crc16(b.data(), AKT_POSE_OFF_CRC));
  return b;
}

Result<DeviceInfo> parse_info_report(std::span<const std::uint8_t> b) {
  if (b.size() != AKT_INFO_REPORT_SIZE || b[0] != AKT_REPORT_INFO) {
    return fail(Errc::parse, "tracker INFO report has " + std::to_string(b.size()) +
                                 " bytes and ID " + std::to_string(b.empty() ? 0 : b[0]) +
                                 "; expected " + std::to_string(AKT_INFO_REPORT_SIZE) +
                                 " bytes and ID 2");
  }
  DeviceInfo info;
  info.protocol_version = akt_get_u16(b.data() + AKT_INFO_OFF_PROTOCOL);
  info.firmware_version = akt_get_u16(b.data() + AKT_INFO_OFF_FIRMWARE);
  for (std::size_t i = 0; i < AKT_SERIAL_LENGTH; ++i) {
    const std::uint8_t c = b[AKT_INFO_OFF_SERIAL + i];
    if (c == 0) break;
    if (c < 0x20 || c > 0x7E) {
      return fail(Errc::parse, "tracker serial number holds a non-printable byte " +
                                   std::to_string(c) + " at position " + std::to_string(i));
    }
    info.serial.push_back(static_cast<char>(c));
  }
  info.receiver_count = b[AKT_INFO_OFF_RECEIVERS];
  info.min_rate_hz = akt_get_u16(b.data() + AKT_INFO_OFF_MIN_RATE);
  info.max_rate_hz = akt_get_u16(b.data() + AKT_INFO_OFF_MAX_RATE);
  info.rate_hz = akt_get_u16(b.data() + AKT_INFO_OFF_RATE);
  if (info.min_rate_hz == 0 || info.min_rate_hz > info.rate_hz || info.rate_hz > info.max_rate_hz) {
    return fail(Errc::parse, "tracker reports rate " + std::to_string(info.rate_hz) +
                                 " Hz outside its own range " + std::to_string(info.min_rate_hz) +
                                 "-" + std::to_string(info.max_rate_hz) + " Hz");
  }
  return info;
}

Status check_protocol_version(const DeviceInfo& info) {
  if (info.protocol_version == AKT_PROTOCOL_VERSION) {
    if (info.receiver_count != kReceiverCount) {
      return fail(Errc::device, "tracker " + info.serial + " has " +
                                    std::to_string(info.receiver_count) +
                                    " receivers; arkiosk needs " + std::to_string(kReceiverCount));
    }
    return {};
  }
  return fail(Errc::version, "tracker " + info.serial + " speaks protocol version " +
                                 std::to_string(info.protocol_version) +
                                 "; this arkiosk speaks version " +
                                 std::to_string(AKT_PROTOCOL_VERSION) +
                                 " (update the tracker firmware or arkiosk to match)");
}

}  // namespace arkiosk::tracker
