// TrackerStream on a scripted report source: a device that stays open but goes quiet (a
// stalled endpoint, a hung firmware) counts as lost, with its poses cleared and a status
// that says what to do, and counts as back when it sends again. The reports are the
// firmware core's own packing (akt_pack_pose_report).
#include <atomic>
#include <chrono>
#include <memory>
#include <thread>

#include <gtest/gtest.h>

#include "arkiosk/core/time.hpp"
#include "arkiosk/firmware/tracker.h"
#include "arkiosk/tracker/stream.hpp"

namespace arkiosk::tracker {
namespace {

using namespace std::chrono_literals;

struct Script {
  std::atomic<bool> talking{true};
  std::atomic<std::uint16_t> sequence{0};
};

// Sends a report every 2 ms while talking; otherwise each read times out.
class ScriptedSource final : public ReportSource {
 public:
  explicit ScriptedSource(std::shared_ptr<Script> script) : script_(std::move(script)) {
    info_.protocol_version = AKT_PROTOCOL_VERSION;
    info_.serial = "AKT-SCRIPTED";
    info_.receiver_count = AKT_RECEIVER_COUNT;
    info_.min_rate_hz = 1;
    info_.max_rate_hz = 1000;
    info_.rate_hz = 500;
  }
  const DeviceInfo& info() const override { return info_; }
  const std::string& path() const override { return path_; }
  Status set_rate(unsigned) override { return {}; }
  Result<std::optional<std::vector<std::uint8_t>>> read(int timeout_ms) override {
    if (!script_->talking) {
      std::this_thread::sleep_for(std::chrono::milliseconds(timeout_ms));
      return std::optional<std::vector<std::uint8_t>>{};
    }
    std::this_thread::sleep_for(2ms);
    akt_receiver_sample samples[AKT_RECEIVER_COUNT] = {};
    for (auto& s : samples) {
      s.quat[0] = AKT_QUAT_ONE;
      s.valid = true;
    }
    std::vector<std::uint8_t> report(AKT_POSE_REPORT_SIZE);
    const std::uint16_t sequence = script_->sequence++;
    akt_pack_pose_report(report.data(), sequence, std::uint32_t(sequence) * 2000u, 0, samples);
    return std::optional<std::vector<std::uint8_t>>(std::move(report));
  }

 private:
  std::shared_ptr<Script> script_;
  DeviceInfo info_;
  std::string path_ = "scripted";
};

template <class Predicate>
bool wait_until(Predicate done, std::chrono::milliseconds limit = 5s) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  while (!done()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(5ms);
  }
  return true;
}

TEST(TrackerStream, ASilentDeviceIsLostWithItsPosesClearedAndIsBackWhenItSendsAgain) {
  auto script = std::make_shared<Script>();
  StreamOptions options;
  options.silence = 150ms;
  options.open_source = [script]() -> Result<std::unique_ptr<ReportSource>> {
    return std::unique_ptr<ReportSource>(std::make_unique<ScriptedSource>(script));
  };
  TrackerStream stream(options);
  ASSERT_TRUE(wait_until([&] { return stream.stats().reports >= 50; }));
  EXPECT_TRUE(stream.stats().connected);
  EXPECT_TRUE(stream.history(Receiver::pointer).latest(monotonic_ns(), 1'000'000'000).has_value());

  const TimeNs quiet_from = monotonic_ns();
  script->talking = false;
  ASSERT_TRUE(wait_until([&] { return stream.stats().silent; }));
  const double noticed_s = double(monotonic_ns() - quiet_from) * 1e-9;
  const StreamStats silent = stream.stats();
  EXPECT_FALSE(silent.connected);
  EXPECT_EQ(silent.disconnects, 1u);
  EXPECT_EQ(silent.connects, 1u);
  EXPECT_NE(silent.status.find("tracker AKT-SCRIPTED at scripted is connected but has sent nothing for"),
            std::string::npos)
      << silent.status;
  EXPECT_NE(silent.status.find("unplug it and plug it in again"), std::string::npos) << silent.status;
  EXPECT_EQ(silent.disconnect_reason, silent.status);
  // Noticed after the silence limit (150 ms; ten periods at 500 Hz are 20 ms), not before.
  EXPECT_GE(noticed_s, 0.15);
  EXPECT_LT(noticed_s, 2.0);
  EXPECT_FALSE(stream.history(Receiver::pointer).latest(monotonic_ns(), 10'000'000'000).has_value())
      << "a pose from before the silence is still served";

  const std::uint64_t reports_before = silent.reports;
  script->sequence += 100;  // it counted on while stalled: that is no loss in transit
  script->talking = true;
  ASSERT_TRUE(wait_until([&] { return stream.stats().connected && stream.stats().reports > reports_before + 20; }));
  const StreamStats back = stream.stats();
  EXPECT_FALSE(back.silent);
  EXPECT_EQ(back.connects, 2u);
  EXPECT_EQ(back.disconnects, 1u);
  EXPECT_EQ(back.lost, 0u);
  EXPECT_EQ(back.status, "streaming from AKT-SCRIPTED");
  EXPECT_TRUE(stream.history(Receiver::pointer).latest(monotonic_ns(), 1'000'000'000).has_value());
}

}  // namespace
}  // namespace arkiosk::tracker
