#pragma once
// A versioned recording of a tracker stream: every raw report as it was read (good or
// malformed) with its host read time, so any recording can be replayed through the
// same parser and become a test.
//
// File layout: the line "AKTREC", a JSON header line
//   {"format": "arkiosk-tracker-recording", "version": 1, "device": {...}, ...}
// then one record per report: u64 read time in ns (little-endian), u8 length, bytes.
// A tail cut off by a power loss is tolerated: reading stops at the last whole record.
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "arkiosk/core/error.hpp"
#include "arkiosk/core/time.hpp"
#include "arkiosk/tracker/report.hpp"
#include "arkiosk/tracker/report_source.hpp"

namespace arkiosk::tracker {

inline constexpr int kRecordingVersion = 1;

struct RecordedReport {
  TimeNs read_ns = 0;
  std::vector<std::uint8_t> bytes;
};

struct Recording {
  DeviceInfo device;
  std::vector<RecordedReport> reports;
  bool truncated = false;  // the file ended inside a record
};

// The pure parser (fuzzed). source names the input in messages.
Result<Recording> parse_recording(std::string_view bytes, std::string_view source);
Result<Recording> load_recording(const std::filesystem::path& path);

class RecordingWriter {
 public:
  static Result<RecordingWriter> create(const std::filesystem::path& path,
                                        const DeviceInfo& device);
  RecordingWriter(RecordingWriter&& other) noexcept;
  RecordingWriter& operator=(RecordingWriter&&) = delete;
  ~RecordingWriter();
  Status append(TimeNs read_ns, std::span<const std::uint8_t> bytes);
  // Flushes and fsyncs; a recording not closed keeps every record written so far.
  Status close();
  std::uint64_t records() const { return records_; }

 private:
  RecordingWriter(std::FILE* file, std::filesystem::path path) : file_(file), path_(std::move(path)) {}
  std::FILE* file_;
  std::filesystem::path path_;
  std::uint64_t records_ = 0;
};

// Plays a recording back in real time, keeping its original spacing; ends with an
// error ("the recording ended") like an unplugged device.
std::unique_ptr<ReportSource> make_replay_source(Recording recording, std::string path);

}  // namespace arkiosk::tracker
