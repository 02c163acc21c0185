// The menu's screen in the event stream (MenuScreenEvents, field/field.hpp): its words sent whole, once
// each time they change, and nothing for a frame that draws the same words.
#include "arkiosk/field/field.hpp"

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include "arkiosk/core/event_log.hpp"

namespace arkiosk::field {
namespace {

namespace fs = std::filesystem;

std::vector<nlohmann::json> menu_screens(const fs::path& path) {
  std::ifstream in(path);
  std::vector<nlohmann::json> out;
  for (std::string line; std::getline(in, line);) {
    auto event = nlohmann::json::parse(line);
    if (event["type"] == "menu_screen") out.push_back(event);
  }
  return out;
}

TEST(MenuScreenEvents, TheScreensWordsAreSentWholeOnceEachTimeTheyChange) {
  const fs::path path = fs::temp_directory_path() / ("arkiosk-menu-events-" + std::to_string(::getpid()) + ".jsonl");
  ASSERT_TRUE(open_events(path.string()));
  MenuScreenEvents events;
  MenuView verdict;
  verdict.screen = Screen::verdict;
  verdict.title = "Register object";
  verdict.body = {"FRE 0.01 mm: good"};
  verdict.legend = "OK: accept  Back: reject";
  events.on_view(verdict, 10);
  events.on_view(verdict, 11);  // the same words: nothing
  MenuView progressed = verdict;
  progressed.progress = 0.5;    // the bar is not words: nothing
  events.on_view(progressed, 12);
  MenuView other = verdict;
  other.body.push_back("ok: FRE 0.006 mm over 4 landmarks");
  events.on_view(other, 13);
  MenuView closed;
  events.on_view(closed, 14);
  close_events();
  const auto screens = menu_screens(path);
  fs::remove(path);
  ASSERT_EQ(screens.size(), 3u);
  EXPECT_EQ(screens[0]["screen"], "verdict");
  EXPECT_EQ(screens[0]["title"], "Register object");
  EXPECT_EQ(screens[0]["body"], nlohmann::json({"FRE 0.01 mm: good"}));
  EXPECT_EQ(screens[0]["legend"], "OK: accept  Back: reject");
  EXPECT_EQ(screens[0]["frame"], 10);
  EXPECT_EQ(screens[1]["body"], nlohmann::json({"FRE 0.01 mm: good", "ok: FRE 0.006 mm over 4 landmarks"}));
  EXPECT_EQ(screens[1]["frame"], 13);
  EXPECT_EQ(screens[2]["screen"], "closed");
  EXPECT_EQ(screens[2]["items"], nlohmann::json::array());
  EXPECT_EQ(screens[2]["selected"], -1);
}

}  // namespace
}  // namespace arkiosk::field
