// The event stream (core/event_log.hpp): JSON lines in time order, the log's errors
// mirrored, a child's stream forwarded with its times, and a full disk ending it cleanly.
#include "arkiosk/core/event_log.hpp"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>

#include "arkiosk/core/log.hpp"
#include "arkiosk/core/time.hpp"

namespace arkiosk {
namespace {

namespace fs = std::filesystem;

class EventLogTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("arkiosk-events-" + std::to_string(::getpid()) + "-" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    close_events();
    fs::remove_all(dir_);
  }
  // Every line of the file, each parsed; a line that is not JSON fails the test.
  static std::vector<nlohmann::json> read_events(const fs::path& path) {
    std::ifstream in(path);
    std::vector<nlohmann::json> events;
    for (std::string line; std::getline(in, line);) {
      auto event = nlohmann::json::parse(line, nullptr, false);
      EXPECT_FALSE(event.is_discarded()) << "not JSON: " << line;
      events.push_back(event);
    }
    return events;
  }
  fs::path dir_;
};

TEST_F(EventLogTest, EachEventIsOneLineWithItsMonotonicTimeTypeAndFields) {
  const fs::path path = dir_ / "events.jsonl";
  ASSERT_TRUE(open_events(path));
  EXPECT_TRUE(events_open());
  const TimeNs before = monotonic_ns();
  emit_event("device_lost", {{"device", "tracker"}, {"frame", 412}, {"reason", "unplugged\nand gone"}});
  emit_event("exit");
  const TimeNs after = monotonic_ns();
  close_events();
  EXPECT_FALSE(events_open());
  emit_event("dropped");  // closed: nothing written

  const auto events = read_events(path);
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[0]["type"], "device_lost");
  EXPECT_EQ(events[0]["device"], "tracker");
  EXPECT_EQ(events[0]["frame"], 412);
  EXPECT_EQ(events[0]["reason"], "unplugged\nand gone");  // a newline in a field stays inside its line
  EXPECT_EQ(events[1]["type"], "exit");
  const TimeNs t0 = events[0]["t_ns"].get<TimeNs>(), t1 = events[1]["t_ns"].get<TimeNs>();
  EXPECT_LE(before, t0);
  EXPECT_LE(t0, t1);
  EXPECT_LE(t1, after);
  // t_ns and type lead each line, for whoever reads it by eye.
  std::ifstream in(path);
  std::string first;
  std::getline(in, first);
  EXPECT_EQ(first.rfind("{\"t_ns\":", 0), 0u) << first;
  EXPECT_NE(first.find("\"type\":\"device_lost\""), std::string::npos) << first;
}

TEST_F(EventLogTest, OpeningTruncatesSoOneRunIsOneStream) {
  const fs::path path = dir_ / "events.jsonl";
  std::ofstream(path) << "{\"t_ns\":1,\"type\":\"old\"}\n";
  ASSERT_TRUE(open_events(path));
  emit_event("new");
  close_events();
  const auto events = read_events(path);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0]["type"], "new");
}

TEST_F(EventLogTest, LinesFromManyThreadsStayWholeAndInTimeOrder) {
  const fs::path path = dir_ / "events.jsonl";
  ASSERT_TRUE(open_events(path));
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([t] {
      for (int i = 0; i < 500; ++i) emit_event("tick", {{"thread", t}, {"i", i}, {"pad", std::string(200, 'x')}});
    });
  for (auto& t : threads) t.join();
  close_events();
  const auto events = read_events(path);
  ASSERT_EQ(events.size(), 2000u);
  std::vector<int> next(4, 0);
  TimeNs last = 0;
  for (const auto& e : events) {
    EXPECT_GE(e["t_ns"].get<TimeNs>(), last);
    last = e["t_ns"].get<TimeNs>();
    const int t = e["thread"].get<int>();
    EXPECT_EQ(e["i"].get<int>(), next[static_cast<std::size_t>(t)]++);  // each thread's in its order
  }
}

TEST_F(EventLogTest, TheLogsErrorsAreEventsAndItsWarningsAreNot) {
  const fs::path path = dir_ / "events.jsonl";
  ASSERT_TRUE(open_events(path));
  logger("camera")->warn("a warning");
  logger("camera")->error("camera refused: {}", "640x480, not 1280x720");
  close_events();
  logger("camera")->error("after the close");
  const auto events = read_events(path);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0]["type"], "error");
  EXPECT_EQ(events[0]["module"], "camera");
  EXPECT_EQ(events[0]["message"], "camera refused: 640x480, not 1280x720");
}

TEST_F(EventLogTest, AChildsStreamIsForwardedWithItsOwnTimesAndTheFieldsAdded) {
  const fs::path child = dir_ / "child.jsonl", path = dir_ / "events.jsonl";
  std::ofstream(child) << "{\"t_ns\":5,\"type\":\"started\",\"command\":\"run\"}\n"
                          "not an event\n"
                          "{\"t_ns\":7,\"type\":\"exit\",\"code\":0}\n"
                          "{\"t_ns\":9,\"type\":\"cut sho";  // being written when the child died
  ASSERT_TRUE(open_events(path));
  ASSERT_TRUE(forward_events(child, {{"scene", "table"}}));
  close_events();
  const auto events = read_events(path);
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[0]["t_ns"], 5);
  EXPECT_EQ(events[0]["command"], "run");
  EXPECT_EQ(events[0]["scene"], "table");
  EXPECT_EQ(events[1]["type"], "exit");
  EXPECT_EQ(events[1]["scene"], "table");

  ASSERT_TRUE(open_events(path));
  const auto missing = forward_events(dir_ / "none.jsonl", {});
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().code, Errc::not_found);
}

TEST_F(EventLogTest, APathThatCannotBeCreatedIsAnErrorNamingIt) {
  const fs::path path = dir_ / "no-such-dir" / "events.jsonl";
  const auto opened = open_events(path);
  ASSERT_FALSE(opened);
  EXPECT_EQ(opened.error().code, Errc::io);
  EXPECT_NE(opened.error().message.find(path.string()), std::string::npos) << opened.error().message;
  EXPECT_FALSE(events_open());
}

TEST_F(EventLogTest, AFullDiskEndsTheStreamAndSaysSoOnce) {
  ASSERT_TRUE(open_events("/dev/full"));
  ::testing::internal::CaptureStderr();
  emit_event("first");
  emit_event("second");
  const std::string said = ::testing::internal::GetCapturedStderr();
  EXPECT_FALSE(events_open());
  EXPECT_NE(said.find("events: cannot write /dev/full: No space left on device; the event stream stops here"),
            std::string::npos)
      << said;
  EXPECT_EQ(said.find("stops here", said.find("stops here") + 1), std::string::npos) << "said more than once: " << said;
}

}  // namespace
}  // namespace arkiosk
