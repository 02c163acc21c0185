// Recordings: written and parsed back, a cut-off tail kept, bad files refused, and a
// replay that keeps the recorded timing and ends like an unplugged device.
#include "arkiosk/tracker/recording.hpp"

#include <chrono>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "arkiosk/core/file.hpp"

namespace arkiosk::tracker {
namespace {

DeviceInfo device() {
  DeviceInfo d;
  d.serial = "AKT-REC-1";
  d.protocol_version = 1;
  d.receiver_count = 3;
  d.min_rate_hz = 1;
  d.max_rate_hz = 1000;
  d.rate_hz = 500;
  return d;
}

std::filesystem::path temp(const char* name) { return std::filesystem::temp_directory_path() / name; }

std::string write_sample(const std::filesystem::path& path, int reports) {
  auto writer = RecordingWriter::create(path, device());
  EXPECT_TRUE(writer);
  for (int i = 0; i < reports; ++i) {
    std::vector<std::uint8_t> bytes(62, static_cast<std::uint8_t>(i));
    EXPECT_TRUE(writer->append(1'000'000'000 + TimeNs(i) * 2'000'000, bytes));
  }
  EXPECT_TRUE(writer->close());
  return *read_file(path);
}

TEST(TrackerRecording, RoundTripsEveryRecordAndTheDevice) {
  const auto path = temp("arkiosk-rec-roundtrip.aktrec");
  write_sample(path, 100);
  const auto rec = load_recording(path);
  ASSERT_TRUE(rec) << rec.error().message;
  EXPECT_FALSE(rec->truncated);
  EXPECT_EQ(rec->device.serial, "AKT-REC-1");
  EXPECT_EQ(rec->device.rate_hz, 500u);
  ASSERT_EQ(rec->reports.size(), 100u);
  EXPECT_EQ(rec->reports[7].read_ns, 1'014'000'000);
  EXPECT_EQ(rec->reports[7].bytes, std::vector<std::uint8_t>(62, 7));
  std::filesystem::remove(path);
}

TEST(TrackerRecording, ACutOffTailKeepsEverythingBeforeIt) {
  const auto path = temp("arkiosk-rec-cut.aktrec");
  const std::string whole = write_sample(path, 10);
  for (std::size_t cut : {whole.size() - 1, whole.size() - 62, whole.size() - 70}) {
    const auto rec = parse_recording(std::string_view(whole).substr(0, cut), "cut.aktrec");
    ASSERT_TRUE(rec) << rec.error().message;
    EXPECT_TRUE(rec->truncated);
    EXPECT_EQ(rec->reports.size(), 9u) << cut;
  }
  std::filesystem::remove(path);
}

TEST(TrackerRecording, BadFilesAreRefusedNamingWhatIsWrong) {
  const auto path = temp("arkiosk-rec-bad.aktrec");
  const std::string whole = write_sample(path, 3);
  std::filesystem::remove(path);

  EXPECT_NE(parse_recording("hello", "x.aktrec").error().message.find("no AKTREC line"),
            std::string::npos);
  EXPECT_NE(parse_recording("AKTREC\n{\"format\": \"arkiosk-tracker-recording\"", "x.aktrec")
                .error().message.find("header line is cut off"),
            std::string::npos);
  EXPECT_NE(parse_recording("AKTREC\n{\"format\": \"other\"}\n", "x.aktrec")
                .error().message.find("not valid JSON of format"),
            std::string::npos);
  const auto future = parse_recording(
      "AKTREC\n{\"format\": \"arkiosk-tracker-recording\", \"version\": 2, \"device\": {}}\n",
      "x.aktrec");
  ASSERT_FALSE(future);
  EXPECT_EQ(future.error().code, Errc::version);
  EXPECT_NE(future.error().message.find("version 2 is not supported (this build reads version 1)"),
            std::string::npos);
  std::string bad_length = whole;
  bad_length[whole.find('\n', 7) + 1 + 8] = 99;  // the first record's length byte
  EXPECT_NE(parse_recording(bad_length, "x.aktrec").error().message.find("claims 99 bytes"),
            std::string::npos);
  EXPECT_EQ(load_recording("/nonexistent.aktrec").error().code, Errc::not_found);
  // A count out of unsigned's range, negative or fractional is named, not converted.
  for (const char* rate : {"2e56", "-1", "1.5", "4294967296", "\"1000\""}) {
    const auto r = parse_recording(std::string("AKTREC\n{\"format\": \"arkiosk-tracker-recording\", \"version\": 1, "
                                               "\"device\": {\"rate_hz\": ") + rate + "}}\n", "x.aktrec");
    ASSERT_FALSE(r) << rate;
    EXPECT_EQ(r.error().message, "x.aktrec: the recording's \"device\".rate_hz is not an integer from 0 to 4294967295")
        << rate;
  }
  EXPECT_EQ(parse_recording("AKTREC\n{\"format\": \"arkiosk-tracker-recording\", \"version\": 1, "
                            "\"device\": {\"serial\": 7}}\n", "x.aktrec").error().message,
            "x.aktrec: the recording's \"device\".serial is not a string");
}

TEST(TrackerRecording, ReplayKeepsTheRecordedSpacingAndThenEnds) {
  const auto path = temp("arkiosk-rec-replay.aktrec");
  write_sample(path, 50);  // 2 ms apart: 98 ms from first to last
  const auto recording = load_recording(path);
  ASSERT_TRUE(recording);
  std::filesystem::remove(path);
  // The replay's clock starts when the source is made, so the stopwatch starts first.
  const auto start = std::chrono::steady_clock::now();
  auto source = make_replay_source(*recording, path.string());
  EXPECT_EQ(source->info().serial, "AKT-REC-1");
  int got = 0;
  for (;;) {
    auto r = source->read(50);
    if (!r) {
      EXPECT_NE(r.error().message.find("ended"), std::string::npos);
      break;
    }
    if (*r) {
      EXPECT_EQ(**r, std::vector<std::uint8_t>(62, static_cast<std::uint8_t>(got)));
      ++got;
    }
  }
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(got, 50);
  EXPECT_GE(ms, 97.0);
  EXPECT_LT(ms, 400.0);
}

}  // namespace
}  // namespace arkiosk::tracker
