// Snapshot specs (`arkiosk run --snapshot`): parsed, refused with the reason, and due
// exactly once when their trigger plus delay has passed.
#include "arkiosk/runtime/runtime.hpp"

#include <gtest/gtest.h>

namespace arkiosk::runtime {
namespace {

constexpr TimeNs kS = 1'000'000'000;

TEST(Snapshots, SpecsAreParsed) {
  auto a = parse_snapshot("fig-5.1=3");
  ASSERT_TRUE(a) << a.error().message;
  EXPECT_EQ(a->name, "fig-5.1");
  EXPECT_EQ(a->trigger, SnapshotTrigger::time);
  EXPECT_DOUBLE_EQ(a->delay_s, 3.0);
  EXPECT_FALSE(a->wireframe);
  auto b = parse_snapshot("fig_6.2=rest+0.5");
  ASSERT_TRUE(b) << b.error().message;
  EXPECT_EQ(b->trigger, SnapshotTrigger::rest);
  EXPECT_DOUBLE_EQ(b->delay_s, 0.5);
  auto c = parse_snapshot("hit=blocked,wireframe");
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_EQ(c->trigger, SnapshotTrigger::blocked);
  EXPECT_DOUBLE_EQ(c->delay_s, 0.0);
  EXPECT_TRUE(c->wireframe);
  auto d = parse_snapshot("shown=verdict+1.5");
  ASSERT_TRUE(d) << d.error().message;
  EXPECT_EQ(d->trigger, SnapshotTrigger::verdict);
  EXPECT_DOUBLE_EQ(d->delay_s, 1.5);
}

TEST(Snapshots, BadSpecsAreNamedWithWhatIsWrong) {
  const auto why = [](const char* spec) {
    auto r = parse_snapshot(spec);
    EXPECT_FALSE(r) << spec;
    return r ? std::string() : r.error().message;
  };
  EXPECT_NE(why("fig").find("no '='"), std::string::npos);
  EXPECT_NE(why("=3").find("no name"), std::string::npos);
  EXPECT_NE(why("../etc/passwd=3").find("not '/'"), std::string::npos);
  EXPECT_NE(why("a=soon").find("'soon' is not a number of seconds"), std::string::npos);
  EXPECT_NE(why("a=-1").find("not a number of seconds"), std::string::npos);
  EXPECT_NE(why("a=nan").find("not a number of seconds"), std::string::npos);
  EXPECT_NE(why("a=rest+").find("'' is not a number"), std::string::npos);
  EXPECT_NE(why("a=3+1").find("a time takes no '+'"), std::string::npos);
  EXPECT_NE(why("a=3,wire").find("'wire' is not 'wireframe'"), std::string::npos);
}

TEST(Snapshots, EachIsDueOnceAfterItsTriggerAndDelay) {
  std::vector<SnapshotSpec> specs;
  for (const char* s : {"early=1", "drop=rest+0.5", "hit=blocked,wireframe"}) specs.push_back(*parse_snapshot(s));
  auto schedule = SnapshotSchedule::create(specs);
  ASSERT_TRUE(schedule);
  SnapshotSchedule& sc = *schedule;
  EXPECT_TRUE(sc.due(100 * kS).empty());  // no first frame yet: time does not run
  sc.on_first_frame(10 * kS);
  sc.on_first_frame(12 * kS);  // only the first counts
  EXPECT_TRUE(sc.due(10 * kS + kS - 1).empty());
  auto now = sc.due(11 * kS);
  ASSERT_EQ(now.size(), 1u);
  EXPECT_EQ(now[0].name, "early");
  EXPECT_TRUE(sc.due(12 * kS).empty());  // once
  sc.on_rest(20 * kS);
  EXPECT_TRUE(sc.due(20 * kS).empty());
  EXPECT_FALSE(sc.wireframe_due(30 * kS));
  EXPECT_EQ(sc.due(20 * kS + kS / 2).size(), 1u);
  EXPECT_FALSE(sc.all_taken());
  sc.on_blocked(25 * kS);
  EXPECT_TRUE(sc.wireframe_due(25 * kS));
  EXPECT_EQ(sc.due(25 * kS).at(0).name, "hit");
  EXPECT_FALSE(sc.wireframe_due(25 * kS));
  EXPECT_TRUE(sc.all_taken());
}

TEST(Snapshots, AVerdictSnapshotCountsFromTheFirstVerdictShownNotFromTheFirstFrame) {
  auto schedule = SnapshotSchedule::create({*parse_snapshot("shown=verdict+1.5"), *parse_snapshot("late=2")});
  ASSERT_TRUE(schedule);
  SnapshotSchedule& sc = *schedule;
  sc.on_first_frame(1 * kS);
  EXPECT_EQ(sc.due(3 * kS).at(0).name, "late");
  EXPECT_TRUE(sc.due(100 * kS).empty());  // no verdict yet
  sc.on_verdict(200 * kS);
  sc.on_verdict(201 * kS);  // only the first counts
  EXPECT_TRUE(sc.due(200 * kS + kS).empty());
  EXPECT_EQ(sc.due(201 * kS + kS / 2).at(0).name, "shown");
  EXPECT_TRUE(sc.all_taken());
}

TEST(Snapshots, ANameTwiceIsRefused) {
  auto r = SnapshotSchedule::create({*parse_snapshot("a=1"), *parse_snapshot("a=rest")});
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("'a' is asked for twice"), std::string::npos);
}

}  // namespace
}  // namespace arkiosk::runtime
