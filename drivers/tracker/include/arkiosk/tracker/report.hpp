#pragma once
// Pure parsers for the tracker's reports (firmware/protocol): bytes in, values in SI
// units out, every length, field and range checked. No I/O, never throws; fuzzed.
#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "arkiosk/core/error.hpp"
#include "arkiosk/core/transform.hpp"

namespace arkiosk::tracker {

enum class Receiver : std::uint8_t { camera = 0, object = 1, pointer = 2 };
inline constexpr std::size_t kReceiverCount = 3;
std::string_view to_string(Receiver r);

struct ReceiverPose {
  bool valid = false;         // the tracker has a fix
  bool out_of_range = false;  // outside the working volume (the pose is not to be trusted)
  Transform T_tracker_receiver = Transform::Identity();
};

struct PoseReport {
  std::uint16_t sequence = 0;
  std::uint32_t device_time_us = 0;
  bool pointer_button = false;
  bool secondary_button = false;
  std::array<ReceiverPose, kReceiverCount> receivers;
};

// Why a report was rejected; counted separately by the driver.
enum class ReportFault : std::uint8_t {
  length,          // not the report's size
  report_id,       // not a pose report
  crc,             // corrupted in transit
  reserved_bits,   // a flag or button bit the protocol keeps zero
  quaternion,      // a valid receiver whose quaternion is not unit length
  count_           // number of faults
};
std::string_view to_string(ReportFault fault);

struct ParseFailure {
  ReportFault fault;
  std::string message;
};

// Parses one input report as hidraw delivers it (report ID first).
tl::expected<PoseReport, ParseFailure> parse_pose_report(std::span<const std::uint8_t> bytes);

// Packs a report the way the firmware does; for tests, the emulator and replay.
std::array<std::uint8_t, 62> pack_pose_report(const PoseReport& report);

struct DeviceInfo {
  unsigned protocol_version = 0;
  unsigned firmware_version = 0;  // major << 8 | minor
  std::string serial;
  unsigned receiver_count = 0;
  unsigned min_rate_hz = 0, max_rate_hz = 0, rate_hz = 0;
};

// Parses a GET_INFO feature report. Checks its shape only; the protocol version is
// the handshake's to judge (check_protocol_version).
Result<DeviceInfo> parse_info_report(std::span<const std::uint8_t> bytes);

// Refuses a device whose protocol differs from ours, naming both versions.
Status check_protocol_version(const DeviceInfo& info);

}  // namespace arkiosk::tracker
