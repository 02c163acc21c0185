// The firmware core on the host: scheduling against a simulated clock, packing, and
// the feature commands, with the wire format read back through the protocol header.
#include "arkiosk/firmware/tracker.h"

#include <cstring>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace {

// A simulated board: a settable clock, fixed sensors, and a recorded IN endpoint.
struct FakeBoard {
  std::uint32_t now = 0;
  std::vector<std::vector<std::uint8_t>> sent;
  akt_receiver_sample samples[AKT_RECEIVER_COUNT] = {};
  std::uint8_t buttons = 0;
  int refuse_next = 0;

  akt_hal hal() {
    return {this, [](void* c) { return static_cast<FakeBoard*>(c)->now; },
            [](void* c, akt_receiver_sample* out, std::uint8_t* b) {
              auto* self = static_cast<FakeBoard*>(c);
              std::memcpy(out, self->samples, sizeof self->samples);
              *b = self->buttons;
            },
            [](void* c, const std::uint8_t* report, std::size_t length) {
              auto* self = static_cast<FakeBoard*>(c);
              if (self->refuse_next > 0) {
                --self->refuse_next;
                return false;
              }
              self->sent.emplace_back(report, report + length);
              return true;
            }};
  }
};

class TrackerCore : public ::testing::Test {
 protected:
  void start(std::uint16_t rate_hz, std::uint32_t t0 = 0) {
    board.now = t0;
    const akt_hal hal = board.hal();
    akt_tracker_init(&tracker, &hal, "AKT-TEST-0000042", rate_hz);
  }
  // Polls every step_us for duration_us of simulated time.
  void run(std::uint32_t duration_us, std::uint32_t step_us) {
    for (std::uint32_t t = 0; t < duration_us; t += step_us) {
      akt_tracker_poll(&tracker);
      board.now += step_us;
    }
  }
  FakeBoard board;
  akt_tracker tracker{};
};

TEST_F(TrackerCore, SendsExactlyTheConfiguredRate) {
  start(1000);
  run(1'000'000, 50);
  ASSERT_EQ(board.sent.size(), 1000u);
  for (std::size_t i = 1; i < board.sent.size(); ++i) {
    const std::uint32_t t0 = akt_get_u32(board.sent[i - 1].data() + AKT_POSE_OFF_TIME_US);
    const std::uint32_t t1 = akt_get_u32(board.sent[i].data() + AKT_POSE_OFF_TIME_US);
    EXPECT_EQ(t1 - t0, 1000u);
    EXPECT_EQ(akt_get_u16(board.sent[i].data() + AKT_POSE_OFF_SEQUENCE), i);
  }
  EXPECT_EQ(tracker.counters.reports_missed, 0u);
}

TEST_F(TrackerCore, AverageRateIsExactWhenThePeriodIsNotWholeMicroseconds) {
  start(240);  // 4166.67 us
  run(10'000'000, 10);
  EXPECT_EQ(board.sent.size(), 2400u);
}

TEST_F(TrackerCore, KeepsItsRateAcrossTheMicrosecondClockWrap) {
  start(1000, 0xFFF00000u);  // wraps about 1.05 s in
  run(2'000'000, 50);
  EXPECT_EQ(board.sent.size(), 2000u);
}

TEST_F(TrackerCore, ALatePollCountsTheLostSlotsAndSendsOneFreshSample) {
  start(1000);
  akt_tracker_poll(&tracker);  // slot 0 at t = 0
  board.now = 5500;            // slots 1..4 have passed; slot 5 is due
  EXPECT_TRUE(akt_tracker_poll(&tracker));
  EXPECT_FALSE(akt_tracker_poll(&tracker));
  EXPECT_EQ(board.sent.size(), 2u);
  EXPECT_EQ(tracker.counters.reports_missed, 4u);
  EXPECT_EQ(akt_get_u32(board.sent[1].data() + AKT_POSE_OFF_TIME_US), 5500u);
  board.now = 6000;  // and the schedule continues on the 1 ms grid
  EXPECT_TRUE(akt_tracker_poll(&tracker));
}

TEST_F(TrackerCore, ARefusedSendLeavesAGapInTheSequence) {
  start(1000);
  board.refuse_next = 1;
  run(3000, 100);
  ASSERT_EQ(board.sent.size(), 2u);
  EXPECT_EQ(akt_get_u16(board.sent[0].data() + AKT_POSE_OFF_SEQUENCE), 1u);
  EXPECT_EQ(akt_get_u16(board.sent[1].data() + AKT_POSE_OFF_SEQUENCE), 2u);
  EXPECT_EQ(tracker.counters.sends_refused, 1u);
}

TEST(TrackerProtocol, Crc16MatchesTheStandardCheckValue) {
  // CRC-16/CCITT-FALSE's published check value for "123456789" is 0x29B1.
  const char* check = "123456789";
  EXPECT_EQ(akt_crc16(reinterpret_cast<const std::uint8_t*>(check), 9), 0x29B1u);
}

TEST(TrackerProtocol, Int24FieldsSignExtend) {
  std::uint8_t b[3];
  for (std::int32_t v : {0, 1, -1, 123456, -123456, static_cast<std::int32_t>(AKT_POSITION_MAX),
                         static_cast<std::int32_t>(AKT_POSITION_MIN)}) {
    akt_put_i24(b, v);
    EXPECT_EQ(akt_get_i24(b), v);
  }
}

TEST(TrackerProtocol, PackedPoseReportHasTheDocumentedLayout) {
  akt_receiver_sample s[AKT_RECEIVER_COUNT] = {};
  s[0] = {{100, -200, 300}, {AKT_QUAT_ONE, 0, 0, 0}, true, false};
  s[1] = {{9'000'000, 0, -9'000'000}, {0, AKT_QUAT_ONE, 0, 0}, true, false};  // beyond ±83 m
  s[2] = {{1, 2, 3}, {11585, 0, 11585, 0}, false, true};
  std::uint8_t r[AKT_POSE_REPORT_SIZE];
  akt_pack_pose_report(r, 0xBEEF, 0x01020304u, 0xFF, s);
  EXPECT_EQ(r[0], AKT_REPORT_POSE);
  EXPECT_EQ(akt_get_u16(r + AKT_POSE_OFF_SEQUENCE), 0xBEEFu);
  EXPECT_EQ(akt_get_u32(r + AKT_POSE_OFF_TIME_US), 0x01020304u);
  EXPECT_EQ(r[AKT_POSE_OFF_BUTTONS], AKT_BUTTON_MASK);  // reserved bits never go out
  // Receiver 0 and 1 valid; 1 clamped, 2 reported out of range.
  EXPECT_EQ(r[AKT_POSE_OFF_FLAGS], AKT_FLAG_VALID(0) | AKT_FLAG_VALID(1) |
                                       AKT_FLAG_OUT_OF_RANGE(1) | AKT_FLAG_OUT_OF_RANGE(2));
  const std::uint8_t* r1 = r + AKT_POSE_OFF_RECEIVERS + AKT_RECEIVER_SIZE;
  EXPECT_EQ(akt_get_i24(r1), AKT_POSITION_MAX);
  EXPECT_EQ(akt_get_i24(r1 + 6), AKT_POSITION_MIN);
  EXPECT_EQ(akt_get_i16(r1 + 11), AKT_QUAT_ONE);  // qx
  EXPECT_EQ(akt_get_i24(r + AKT_POSE_OFF_RECEIVERS + 3), -200);
  EXPECT_EQ(akt_get_u16(r + AKT_POSE_OFF_CRC), akt_crc16(r, AKT_POSE_OFF_CRC));
}

TEST_F(TrackerCore, InfoReportsVersionsSerialAndRates) {
  start(500);
  std::uint8_t info[AKT_INFO_REPORT_SIZE];
  ASSERT_EQ(akt_tracker_get_feature(&tracker, AKT_REPORT_INFO, info, sizeof info),
            AKT_INFO_REPORT_SIZE);
  EXPECT_EQ(info[0], AKT_REPORT_INFO);
  EXPECT_EQ(akt_get_u16(info + AKT_INFO_OFF_PROTOCOL), AKT_PROTOCOL_VERSION);
  EXPECT_EQ(std::string(reinterpret_cast<char*>(info + AKT_INFO_OFF_SERIAL), AKT_SERIAL_LENGTH),
            "AKT-TEST-0000042");
  EXPECT_EQ(info[AKT_INFO_OFF_RECEIVERS], AKT_RECEIVER_COUNT);
  EXPECT_EQ(akt_get_u16(info + AKT_INFO_OFF_MIN_RATE), AKT_RATE_MIN_HZ);
  EXPECT_EQ(akt_get_u16(info + AKT_INFO_OFF_MAX_RATE), AKT_RATE_MAX_HZ);
  EXPECT_EQ(akt_get_u16(info + AKT_INFO_OFF_RATE), 500u);
  EXPECT_EQ(akt_tracker_get_feature(&tracker, AKT_REPORT_INFO, info, 10), -AKT_ERR_LENGTH);
  EXPECT_EQ(akt_tracker_get_feature(&tracker, 0x7F, info, sizeof info), -AKT_ERR_UNKNOWN_REPORT);
  EXPECT_EQ(akt_tracker_get_feature(&tracker, AKT_REPORT_POSE, info, sizeof info),
            -AKT_ERR_UNKNOWN_REPORT);
}

TEST_F(TrackerCore, SetRateChangesTheScheduleAndRejectsOutOfRange) {
  start(1000);
  std::uint8_t rate[AKT_RATE_REPORT_SIZE] = {AKT_REPORT_RATE};
  akt_put_u16(rate + AKT_RATE_OFF_HZ, 250);
  ASSERT_EQ(akt_tracker_set_feature(&tracker, rate, sizeof rate), AKT_OK);
  run(1'000'000, 50);
  EXPECT_EQ(board.sent.size(), 250u);

  for (std::uint16_t bad : {std::uint16_t{0}, std::uint16_t{1001}, std::uint16_t{65535}}) {
    akt_put_u16(rate + AKT_RATE_OFF_HZ, bad);
    EXPECT_EQ(akt_tracker_set_feature(&tracker, rate, sizeof rate), -AKT_ERR_RANGE) << bad;
  }
  EXPECT_EQ(akt_tracker_set_feature(&tracker, rate, 2), -AKT_ERR_LENGTH);
  std::uint8_t readback[AKT_RATE_REPORT_SIZE];
  ASSERT_EQ(akt_tracker_get_feature(&tracker, AKT_REPORT_RATE, readback, sizeof readback), 3);
  EXPECT_EQ(akt_get_u16(readback + AKT_RATE_OFF_HZ), 250u);  // unchanged by the rejects
}

TEST_F(TrackerCore, ConfigRoundTripsAndBadValuesChangeNothing) {
  start(1000);
  const std::uint8_t good[AKT_CONFIG_REPORT_SIZE] = {AKT_REPORT_CONFIG, AKT_CONFIG_VERSION, 2, 1,
                                                     20};
  ASSERT_EQ(akt_tracker_set_feature(&tracker, good, sizeof good), AKT_OK);
  const std::uint8_t bad_filter[] = {AKT_REPORT_CONFIG, AKT_CONFIG_VERSION, 4, 0, 0};
  const std::uint8_t bad_version[] = {AKT_REPORT_CONFIG, 9, 0, 0, 0};
  const std::uint8_t bad_debounce[] = {AKT_REPORT_CONFIG, AKT_CONFIG_VERSION, 0, 0, 51};
  EXPECT_EQ(akt_tracker_set_feature(&tracker, bad_filter, 5), -AKT_ERR_RANGE);
  EXPECT_EQ(akt_tracker_set_feature(&tracker, bad_version, 5), -AKT_ERR_RANGE);
  EXPECT_EQ(akt_tracker_set_feature(&tracker, bad_debounce, 5), -AKT_ERR_RANGE);
  std::uint8_t readback[AKT_CONFIG_REPORT_SIZE];
  ASSERT_EQ(akt_tracker_get_feature(&tracker, AKT_REPORT_CONFIG, readback, sizeof readback), 5);
  EXPECT_EQ(0, std::memcmp(readback, good, sizeof good));

  const std::uint8_t info[AKT_INFO_REPORT_SIZE] = {AKT_REPORT_INFO};
  EXPECT_EQ(akt_tracker_set_feature(&tracker, info, sizeof info), -AKT_ERR_READ_ONLY);
  EXPECT_EQ(akt_tracker_set_feature(&tracker, info, 0), -AKT_ERR_LENGTH);
}

}  // namespace
