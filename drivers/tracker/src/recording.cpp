#include "arkiosk/tracker/recording.hpp"

#include <cerrno>
#include <cstring>
#include <limits>
#include <utility>
#include <thread>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "arkiosk/core/file.hpp"

namespace arkiosk::tracker {
namespace {

constexpr std::string_view kMagic = "AKTREC\n";
constexpr std::size_t kMaxReport = 64;

nlohmann::json device_json(const DeviceInfo& d) {
  return {{"serial", d.serial}, {"protocol_version", d.protocol_version},
          {"firmware_version", d.firmware_version}, {"receivers", d.receiver_count},
          {"min_rate_hz", d.min_rate_hz}, {"max_rate_hz", d.max_rate_hz}, {"rate_hz", d.rate_hz}};
}

}  // namespace

Result<Recording> parse_recording(std::string_view bytes, std::string_view source) {
  const std::string where(source);
  if (bytes.substr(0, kMagic.size()) != kMagic)
    return fail(Errc::parse, where + ": not an arkiosk tracker recording (no AKTREC line)");
  const auto header_end = bytes.find('\n', kMagic.size());
  if (header_end == std::string_view::npos)
    return fail(Errc::parse, where + ": the recording's header line is cut off");
  const auto header = nlohmann::json::parse(bytes.substr(kMagic.size(), header_end - kMagic.size()),
                                            nullptr, /*allow_exceptions=*/false);
  // value() would throw on a "format" that is not a string (found by fuzz_tracker_recording).
  const bool named = !header.is_discarded() && header.is_object() && header.contains("format") &&
                     header["format"].is_string() && header["format"].get<std::string>() == "arkiosk-tracker-recording";
  if (!named)
    return fail(Errc::parse, where + ": the recording's header is not valid JSON of format "
                                     "\"arkiosk-tracker-recording\"");
  const auto version = header.find("version");
  if (version == header.end() || !version->is_number_integer())
    return fail(Errc::parse, where + ": the recording's header has no integer \"version\"");
  if (version->get<std::int64_t>() != kRecordingVersion) {
    return fail(Errc::version, where + ": recording format version " +
                                   std::to_string(version->get<std::int64_t>()) +
                                   " is not supported (this build reads version " +
                                   std::to_string(kRecordingVersion) + ")");
  }
  Recording out;
  const auto device = header.find("device");
  if (device == header.end() || !device->is_object())
    return fail(Errc::parse, where + ": the recording's header has no \"device\"");
  const auto serial = device->find("serial");
  if (serial != device->end() && !serial->is_string())
    return fail(Errc::parse, where + ": the recording's \"device\".serial is not a string");
  if (serial != device->end()) out.device.serial = serial->get<std::string>();
  // Each count is an integer from 0 to UINT_MAX (absent: 0). value<unsigned>() would take
  // 2e56 or -1 and convert it out of range (UBSan, found by fuzz_tracker_recording).
  const std::pair<const char*, unsigned*> counts[] = {
      {"protocol_version", &out.device.protocol_version}, {"firmware_version", &out.device.firmware_version},
      {"receivers", &out.device.receiver_count},          {"min_rate_hz", &out.device.min_rate_hz},
      {"max_rate_hz", &out.device.max_rate_hz},           {"rate_hz", &out.device.rate_hz}};
  for (const auto& [key, field] : counts) {
    const auto v = device->find(key);
    if (v == device->end()) continue;
    if (!v->is_number_unsigned() || v->get<std::uint64_t>() > std::numeric_limits<unsigned>::max()) {
      return fail(Errc::parse, where + ": the recording's \"device\"." + key + " is not an integer from 0 to " +
                                   std::to_string(std::numeric_limits<unsigned>::max()));
    }
    *field = static_cast<unsigned>(v->get<std::uint64_t>());
  }

  std::size_t at = header_end + 1;
  while (at < bytes.size()) {
    if (bytes.size() - at < 9) {
      out.truncated = true;
      break;
    }
    const auto* p = reinterpret_cast<const std::uint8_t*>(bytes.data() + at);
    std::uint64_t t = 0;
    for (int i = 7; i >= 0; --i) t = (t << 8) | p[i];
    const std::size_t length = p[8];
    if (length == 0 || length > kMaxReport) {
      return fail(Errc::parse, where + ": record " + std::to_string(out.reports.size()) +
                                   " claims " + std::to_string(length) +
                                   " bytes; a report has 1 to 64");
    }
    if (bytes.size() - at - 9 < length) {
      out.truncated = true;
      break;
    }
    out.reports.push_back({static_cast<TimeNs>(t), std::vector<std::uint8_t>(p + 9, p + 9 + length)});
    at += 9 + length;
  }
  return out;
}

Result<Recording> load_recording(const std::filesystem::path& path) {
  auto text = read_file(path);
  if (!text) return tl::unexpected(text.error());
  return parse_recording(*text, path.string());
}

Result<RecordingWriter> RecordingWriter::create(const std::filesystem::path& path,
                                                const DeviceInfo& device) {
  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (file == nullptr)
    return fail(Errc::io, path.string() + ": cannot create the recording: " + std::strerror(errno));
  const nlohmann::json header = {{"format", "arkiosk-tracker-recording"},
                                 {"version", kRecordingVersion},
                                 {"created_unix_ns", wall_clock_ns()},
                                 {"device", device_json(device)}};
  const std::string head = std::string(kMagic) + header.dump() + "\n";
  if (std::fwrite(head.data(), 1, head.size(), file) != head.size()) {
    std::fclose(file);
    return fail(Errc::io, path.string() + ": cannot write the recording's header");
  }
  return RecordingWriter(file, path);
}

RecordingWriter::RecordingWriter(RecordingWriter&& other) noexcept
    : file_(other.file_), path_(std::move(other.path_)), records_(other.records_) {
  other.file_ = nullptr;
}

RecordingWriter::~RecordingWriter() {
  if (file_ != nullptr) (void)close();
}

Status RecordingWriter::append(TimeNs read_ns, std::span<const std::uint8_t> bytes) {
  if (file_ == nullptr) return fail(Errc::io, path_.string() + ": the recording is closed");
  if (bytes.empty() || bytes.size() > kMaxReport)
    return fail(Errc::invalid_argument, "a report of " + std::to_string(bytes.size()) +
                                            " bytes cannot be recorded (1 to 64)");
  std::uint8_t head[9];
  auto t = static_cast<std::uint64_t>(read_ns);
  for (int i = 0; i < 8; ++i, t >>= 8) head[i] = static_cast<std::uint8_t>(t & 0xFF);
  head[8] = static_cast<std::uint8_t>(bytes.size());
  if (std::fwrite(head, 1, 9, file_) != 9 ||
      std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size()) {
    return fail(Errc::io, path_.string() + ": cannot write the recording: " + std::strerror(errno));
  }
  ++records_;
  return {};
}

Status RecordingWriter::close() {
  if (file_ == nullptr) return {};
  const bool flushed = std::fflush(file_) == 0 && ::fsync(fileno(file_)) == 0;
  const bool closed = std::fclose(file_) == 0;
  file_ = nullptr;
  if (!flushed || !closed)
    return fail(Errc::io, path_.string() + ": cannot finish the recording: " + std::strerror(errno));
  return {};
}

namespace {

class ReplaySource final : public ReportSource {
 public:
  ReplaySource(Recording recording, std::string path)
      : recording_(std::move(recording)), path_(std::move(path)), start_ns_(monotonic_ns()) {}
  const DeviceInfo& info() const override { return recording_.device; }
  const std::string& path() const override { return path_; }
  Status set_rate(unsigned) override { return {}; }  // the recorded rate is what it is

  Result<std::optional<std::vector<std::uint8_t>>> read(int timeout_ms) override {
    if (next_ >= recording_.reports.size())
      return fail(Errc::not_found, "the recording " + path_ + " ended");
    const RecordedReport& r = recording_.reports[next_];
    const TimeNs due = start_ns_ + (r.read_ns - recording_.reports.front().read_ns);
    const TimeNs now = monotonic_ns();
    if (due - now > TimeNs(timeout_ms) * 1'000'000) {
      std::this_thread::sleep_for(std::chrono::milliseconds(timeout_ms));
      return std::optional<std::vector<std::uint8_t>>();
    }
    if (due > now) std::this_thread::sleep_for(std::chrono::nanoseconds(due - now));
    ++next_;
    return std::optional(r.bytes);
  }

 private:
  Recording recording_;
  std::string path_;
  TimeNs start_ns_;
  std::size_t next_ = 0;
};

}  // namespace

std::unique_ptr<ReportSource> make_replay_source(Recording recording, std::string path) {
  return std::make_unique<ReplaySource>(std::move(recording), std::move(path));
}

}  // namespace arkiosk::tracker
