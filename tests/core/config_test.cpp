// TOML configuration: every kind of bad input is an error that names the file, the
// line, the key, the value and what is allowed, and nothing is applied.
#include "arkiosk/core/config.hpp"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

namespace arkiosk {
namespace {

struct Settings {
  bool flag = false;
  int width = 640;
  double near_m = 0.05;
  std::string mode = "composite";
  std::string name = "kiosk";
};

class ConfigTest : public ::testing::Test {
 protected:
  ConfigTest() {
    schema.add_bool("render.wireframe", &s.flag, "show wireframes");
    schema.add_integer("camera.width", &s.width, 16, 8192, "frame width");
    schema.add_real("render.near_m", &s.near_m, 0.001, 10.0, "near plane");
    schema.add_string("render.output", &s.mode, {"composite", "luma_key", "alpha_key"},
                      "output mode");
    schema.add_string("name", &s.name, {}, "box name");
  }
  // Loads text and returns the error message ("" when it loaded).
  std::string load(const std::string& text) {
    auto r = schema.load_string(text, "bad.toml");
    return r ? "" : r.error().message;
  }
  Settings s;
  ConfigSchema schema;
};

TEST_F(ConfigTest, EmptyFileKeepsDefaults) {
  EXPECT_EQ(load(""), "");
  EXPECT_EQ(s.width, 640);
  EXPECT_EQ(s.mode, "composite");
}

TEST_F(ConfigTest, ValidFileSetsEveryType) {
  EXPECT_EQ(load("name = \"lobby\"\n[camera]\nwidth = 1280\n[render]\nwireframe = true\n"
                 "near_m = 1\noutput = \"luma_key\"\n"),
            "");
  EXPECT_EQ(s.name, "lobby");
  EXPECT_EQ(s.width, 1280);
  EXPECT_TRUE(s.flag);
  EXPECT_DOUBLE_EQ(s.near_m, 1.0);  // an integer is accepted where a number is wanted
  EXPECT_EQ(s.mode, "luma_key");
}

TEST_F(ConfigTest, DottedKeysAndInlineTablesAreTheSameKeys) {
  EXPECT_EQ(load("camera.width = 800\nrender = { output = \"alpha_key\" }\n"), "");
  EXPECT_EQ(s.width, 800);
  EXPECT_EQ(s.mode, "alpha_key");
}

TEST_F(ConfigTest, UnknownKeyNamesFileLineKeyAndSuggestion) {
  const std::string e = load("[camera]\nwidht = 640\n");
  EXPECT_NE(e.find("bad.toml:2:1"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown key 'camera.widht' = 640"), std::string::npos) << e;
  EXPECT_NE(e.find("did you mean 'camera.width'"), std::string::npos) << e;
}

TEST_F(ConfigTest, UnknownKeyFarFromAnyListsTheKnownKeys) {
  const std::string e = load("[tracker]\nrate_hz = 100\n");
  EXPECT_NE(e.find("bad.toml:1:2: unknown table [tracker]"), std::string::npos) << e;
  EXPECT_NE(e.find("known keys: render.wireframe, camera.width"), std::string::npos) << e;
}

TEST_F(ConfigTest, WrongTypeNamesTheTypeAndWhatIsAllowed) {
  const std::string e = load("[camera]\nwidth = \"640\"\n");
  EXPECT_NE(e.find("bad.toml:2:9: key 'camera.width' = \"640\" is a string; allowed: an "
                   "integer from 16 to 8192"),
            std::string::npos)
      << e;
  EXPECT_NE(load("[render]\nwireframe = 1\n").find("is an integer; allowed: true or false"),
            std::string::npos);
  EXPECT_NE(load("[camera]\nwidth = 640.5\n").find("is a floating-point number"),
            std::string::npos);
  EXPECT_NE(load("[render]\nnear_m = [1]\n").find("is an array"), std::string::npos);
  EXPECT_NE(load("camera = 3\n").find("key 'camera' = 3 is an integer; expected the table [camera]"),
            std::string::npos);
}

TEST_F(ConfigTest, OutOfRangeAndNotAllowedValues) {
  EXPECT_NE(load("camera.width = 9000\n")
                .find("key 'camera.width' = 9000 is out of range; allowed: an integer from 16 "
                      "to 8192"),
            std::string::npos);
  EXPECT_NE(load("render.near_m = 0.0\n").find("out of range; allowed: a number from 0.001 to 10"),
            std::string::npos);
  EXPECT_NE(load("render.near_m = nan\n").find("out of range"), std::string::npos);
  EXPECT_NE(load("render.near_m = inf\n").find("out of range"), std::string::npos);
  EXPECT_NE(load("camera.width = 99999999999\n").find("out of range"), std::string::npos);
  const std::string e = load("render.output = \"hdmi\"\n");
  EXPECT_NE(e.find("key 'render.output' = \"hdmi\" is not allowed; allowed: one of "
                   "\"composite\", \"luma_key\", \"alpha_key\""),
            std::string::npos)
      << e;
}

TEST_F(ConfigTest, AllErrorsAreReportedInFileOrderAndNothingIsApplied) {
  const std::string e =
      load("name = \"x\"\n[render]\noutput = \"hdmi\"\nwireframe = true\n[camera]\nwidth = 1\n"
           "bogus = 2\n");
  const auto output = e.find("bad.toml:3:");
  const auto width = e.find("bad.toml:6:");
  const auto bogus = e.find("bad.toml:7:");
  ASSERT_NE(output, std::string::npos) << e;
  ASSERT_NE(width, std::string::npos) << e;
  ASSERT_NE(bogus, std::string::npos) << e;
  EXPECT_LT(output, width);
  EXPECT_LT(width, bogus);
  // The good keys in the same file were not applied either.
  EXPECT_EQ(s.name, "kiosk");
  EXPECT_FALSE(s.flag);
}

TEST_F(ConfigTest, SyntaxErrorNamesLineAndColumn) {
  auto r = schema.load_string("[camera]\nwidth = = 3\n", "bad.toml");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::parse);
  EXPECT_NE(r.error().message.find("bad.toml:2:"), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("not valid TOML"), std::string::npos);
}

TEST_F(ConfigTest, MissingFileIsNotFound) {
  auto r = schema.load_file("/nonexistent/arkiosk.toml");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::not_found);
  EXPECT_NE(r.error().message.find("/nonexistent/arkiosk.toml"), std::string::npos);
}

TEST_F(ConfigTest, ADirectoryIsNotAConfigurationFile) {
  auto r = schema.load_file(std::filesystem::temp_directory_path());
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::invalid_argument);
  EXPECT_NE(r.error().message.find("is not a regular file"), std::string::npos)
      << r.error().message;
}

TEST_F(ConfigTest, DescribeEscapesStringsSoTheyLoadBack) {
  s.name = "C:\\x\"y\ttab";
  ASSERT_EQ(s.name.size(), 10u);
  const std::string text = schema.describe();
  s.name = "other";
  ASSERT_TRUE(schema.load_string(text, "described.toml")) << text;
  EXPECT_EQ(s.name, "C:\\x\"y\ttab");
}

TEST_F(ConfigTest, DescribeWritesAFileThatLoadsBackToTheSameValues) {
  s.width = 1024;
  s.near_m = 0.125;
  s.mode = "alpha_key";
  s.name = "foyer";
  s.flag = true;
  const std::string text = schema.describe();
  Settings fresh;
  ConfigSchema reload;
  reload.add_bool("render.wireframe", &fresh.flag, "");
  reload.add_integer("camera.width", &fresh.width, 16, 8192, "");
  reload.add_real("render.near_m", &fresh.near_m, 0.001, 10.0, "");
  reload.add_string("render.output", &fresh.mode, {"composite", "luma_key", "alpha_key"}, "");
  reload.add_string("name", &fresh.name, {}, "");
  ASSERT_TRUE(reload.load_string(text, "described.toml")) << text;
  EXPECT_EQ(fresh.width, 1024);
  EXPECT_DOUBLE_EQ(fresh.near_m, 0.125);
  EXPECT_EQ(fresh.mode, "alpha_key");
  EXPECT_EQ(fresh.name, "foyer");
  EXPECT_TRUE(fresh.flag);
}

TEST_F(ConfigTest, AFileAnotherUserCouldHaveWrittenIsRefusedAndNothingApplied) {
  const auto path = std::filesystem::temp_directory_path() / "arkiosk-config-perm-test.toml";
  std::ofstream(path) << "[camera]\nwidth = 320\n";
  std::filesystem::permissions(path, std::filesystem::perms::others_write, std::filesystem::perm_options::add);
  auto r = schema.load_file(path);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::permission);
  EXPECT_NE(r.error().message.find("configuration file " + path.string() + " is writable by every user"),
            std::string::npos)
      << r.error().message;
  EXPECT_EQ(s.width, 640);
  std::filesystem::remove(path);
}

TEST_F(ConfigTest, LoadsFromAFile) {
  const auto path = std::filesystem::temp_directory_path() / "arkiosk-config-test.toml";
  std::ofstream(path) << "[camera]\nwidth = 320\n";
  ASSERT_TRUE(schema.load_file(path));
  EXPECT_EQ(s.width, 320);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace arkiosk
