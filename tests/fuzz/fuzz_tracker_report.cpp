// Fuzz target: the tracker's report parsers over arbitrary bytes (what a broken or
// hostile USB device could send). Properties: never crashes; an accepted pose report
// carries unit-quaternion rotations and packs back to a report that parses to the same
// values; a rejected one names a fault.
#include <cstdint>
#include <span>

#include "fuzz_require.hpp"

#include "arkiosk/tracker/report.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace arkiosk::tracker;
  const std::span<const std::uint8_t> bytes(data, size);
  const auto report = parse_pose_report(bytes);
  if (report) {
    for (const auto& pose : report->receivers) {
      fuzz_require(arkiosk::is_rotation(pose.T_tracker_receiver.linear(), 1e-9),
                   "an accepted receiver pose is a rotation");
    }
    const auto again = parse_pose_report(pack_pose_report(*report));
    fuzz_require(again.has_value(), "a packed report parses");
    fuzz_require(again->sequence == report->sequence &&
                     again->device_time_us == report->device_time_us,
                 "a packed report keeps its sequence and time");
  } else {
    fuzz_require(report.error().fault < ReportFault::count_ && !report.error().message.empty(),
                 "a rejected report names its fault");
  }
  const auto info = parse_info_report(bytes);
  if (info) {
    fuzz_require(info->serial.size() <= 16, "the serial fits its field");
    fuzz_require(info->min_rate_hz <= info->rate_hz && info->rate_hz <= info->max_rate_hz,
                 "an accepted info report has a consistent rate");
    (void)check_protocol_version(*info);
  }
  return 0;
}
