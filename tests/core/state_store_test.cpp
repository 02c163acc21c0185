// The calibration state store: round trips, clear errors for every kind of bad file,
// and the power-cut property: a writer killed at any instant leaves the old or the new
// document, never a torn one.
#include "arkiosk/core/state_store.hpp"

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

namespace arkiosk {
namespace {

namespace fs = std::filesystem;

class StateStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/arkiosk-state-test-XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl), nullptr);
    dir = tmpl;
  }
  void TearDown() override { fs::remove_all(dir); }

  static StateDocument doc(const std::string& marker, int n = 3) {
    nlohmann::json values = nlohmann::json::array();
    for (int i = 0; i < n; ++i) values.push_back(i * 0.5);
    return {"camera_calibration", 2, 0, {{"marker", marker}, {"values", values}}};
  }
  void write_raw(const std::string& name, const std::string& text) {
    std::ofstream(dir / (name + ".json")) << text;
  }
  std::vector<fs::path> temp_files() const {
    std::vector<fs::path> out;
    for (const auto& e : fs::directory_iterator(dir))
      if (e.path().filename().string().find(".tmp-") != std::string::npos) out.push_back(e.path());
    return out;
  }

  fs::path dir;
};

TEST_F(StateStoreTest, SavesAndLoadsTheSameDocument) {
  auto store = StateStore::open(dir / "nested" / "state");
  ASSERT_TRUE(store) << store.error().message;
  ASSERT_TRUE(store->save("camera", doc("a")));
  auto loaded = store->load("camera", "camera_calibration");
  ASSERT_TRUE(loaded) << loaded.error().message;
  EXPECT_EQ(loaded->data, doc("a").data);
  EXPECT_EQ(loaded->schema, 2);
  EXPECT_GT(loaded->saved_unix_ns, 0);
  EXPECT_TRUE(store->exists("camera"));
  EXPECT_TRUE(temp_files().empty());

  // The envelope on disk is versioned.
  std::ifstream in(store->path_of("camera"));
  const auto json = nlohmann::json::parse(in);
  EXPECT_EQ(json.at("arkiosk_state"), StateStore::kEnvelopeVersion);
  EXPECT_EQ(json.at("kind"), "camera_calibration");
}

TEST_F(StateStoreTest, RejectsNamesThatCouldEscapeTheDirectory) {
  auto store = *StateStore::open(dir);
  for (const char* bad : {"", "../etc/passwd", "Camera", "a/b", "x.json",
                          "a-very-long-name-that-goes-on-and-on-and-on-past-sixty-four-chars"}) {
    auto r = store.save(bad, doc("a"));
    ASSERT_FALSE(r) << bad;
    EXPECT_EQ(r.error().code, Errc::invalid_argument);
    EXPECT_NE(r.error().message.find("a-z, 0-9"), std::string::npos);
  }
  EXPECT_FALSE(store.load("../x", "camera_calibration"));
}

TEST_F(StateStoreTest, EveryKindOfBadFileHasItsOwnError) {
  auto store = *StateStore::open(dir);
  auto missing = store.load("pointer", "pointer_tip");
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().code, Errc::not_found);

  write_raw("torn", R"({"arkiosk_state": 1, "kind": "camera_calibration", "sch)");
  auto torn = store.load("torn", "camera_calibration");
  ASSERT_FALSE(torn);
  EXPECT_EQ(torn.error().code, Errc::parse);
  EXPECT_NE(torn.error().message.find("torn.json"), std::string::npos);
  EXPECT_NE(torn.error().message.find("malformed or truncated"), std::string::npos);

  write_raw("future", R"({"arkiosk_state": 99, "kind": "k", "schema": 1, "saved_unix_ns": 1,
                          "data": {}})");
  auto future = store.load("future", "k");
  ASSERT_FALSE(future);
  EXPECT_EQ(future.error().code, Errc::version);
  EXPECT_NE(future.error().message.find("version 99"), std::string::npos);

  write_raw("nokind", R"({"arkiosk_state": 1, "schema": 1, "saved_unix_ns": 1, "data": {}})");
  EXPECT_NE(store.load("nokind", "k").error().message.find("no string \"kind\""),
            std::string::npos);
  write_raw("array", "[1, 2, 3]");
  EXPECT_EQ(store.load("array", "k").error().code, Errc::parse);

  ASSERT_TRUE(store.save("camera", doc("a")));
  auto wrong_kind = store.load("camera", "pointer_tip");
  ASSERT_FALSE(wrong_kind);
  EXPECT_NE(wrong_kind.error().message.find("holds a 'camera_calibration' document, expected "
                                            "'pointer_tip'"),
            std::string::npos);
}

TEST_F(StateStoreTest, ADirectoryInPlaceOfADocumentIsNotAParseError) {
  auto store = *StateStore::open(dir);
  fs::create_directory(dir / "camera.json");
  auto r = store.load("camera", "camera_calibration");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::invalid_argument);
  EXPECT_NE(r.error().message.find("camera.json: is not a regular file"), std::string::npos)
      << r.error().message;
}

TEST_F(StateStoreTest, ADocumentThatCannotBeSerialisedIsRefusedAndTheOldOneKept) {
  auto store = *StateStore::open(dir);
  ASSERT_TRUE(store.save("camera", doc("old")));
  StateDocument bad = doc("new");
  bad.data["label"] = std::string("\xff\xfe not UTF-8");
  auto r = store.save("camera", bad);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::invalid_argument);
  EXPECT_NE(r.error().message.find("cannot be stored"), std::string::npos);
  EXPECT_EQ(store.load("camera", "camera_calibration")->data.at("marker"), "old");
  EXPECT_TRUE(temp_files().empty());
}

TEST_F(StateStoreTest, OpenFailsClearlyWhenAFileIsInTheWay) {
  std::ofstream(dir / "blocker") << "x";
  auto r = StateStore::open(dir / "blocker");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::io);
  EXPECT_NE(r.error().message.find("blocker"), std::string::npos);
}

TEST_F(StateStoreTest, OpenRemovesTempFilesOfDeadWritersOnly) {
  pid_t dead = ::fork();
  if (dead == 0) ::_exit(0);
  ::waitpid(dead, nullptr, 0);
  const fs::path orphan = dir / (".camera.json.tmp-" + std::to_string(dead) + "-0");
  const fs::path live = dir / (".camera.json.tmp-" + std::to_string(::getpid()) + "-0");
  std::ofstream(orphan) << "{";
  std::ofstream(live) << "{";
  ASSERT_TRUE(StateStore::open(dir));
  EXPECT_FALSE(fs::exists(orphan));
  EXPECT_TRUE(fs::exists(live));  // a running writer's file is left alone
}

TEST_F(StateStoreTest, AFailedSaveKeepsTheOldDocument) {
  auto store = *StateStore::open(dir);
  ASSERT_TRUE(store.save("camera", doc("old")));
  // In a child, limit the file size so that writing the new document fails half-way.
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    std::signal(SIGXFSZ, SIG_IGN);
    const rlimit limit{4096, 4096};
    ::setrlimit(RLIMIT_FSIZE, &limit);
    auto r = store.save("camera", doc("new", 20000));
    const bool io_error = !r && r.error().code == Errc::io &&
                          r.error().message.find("cannot write") != std::string::npos;
    ::_exit(io_error ? 0 : 1);
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "the save should have failed with an I/O error";
  auto loaded = store.load("camera", "camera_calibration");
  ASSERT_TRUE(loaded);
  EXPECT_EQ(loaded->data.at("marker"), "old");
  EXPECT_TRUE(temp_files().empty()) << "the failed save left its temporary file";
}

TEST_F(StateStoreTest, ASaveKeepsTheDocumentItReplacesAsTheLastGoodVersion) {
  auto store = *StateStore::open(dir);
  ASSERT_TRUE(store.save("camera", doc("first")));
  EXPECT_FALSE(fs::exists(store.previous_path_of("camera"))) << "nothing was replaced yet";
  ASSERT_TRUE(store.save("camera", doc("second")));
  ASSERT_TRUE(store.save("camera", doc("third")));
  std::ifstream in(store.previous_path_of("camera"));
  const auto previous = nlohmann::json::parse(in);
  EXPECT_EQ(previous.at("data").at("marker"), "second");
  EXPECT_EQ(store.load("camera", "camera_calibration")->data.at("marker"), "third");
  EXPECT_TRUE(temp_files().empty());

  // A corrupt document is not kept as a last good version.
  write_raw("camera", "{\"arkiosk_state\": 1, \"kind\": \"camera_calib");
  ASSERT_TRUE(store.save("camera", doc("fourth")));
  std::ifstream again(store.previous_path_of("camera"));
  EXPECT_EQ(nlohmann::json::parse(again).at("data").at("marker"), "second");
}

TEST_F(StateStoreTest, AnUnusableDocumentIsSetAsideAndItsLastGoodVersionPutBack) {
  auto store = *StateStore::open(dir);
  ASSERT_TRUE(store.save("camera", doc("good")));
  ASSERT_TRUE(store.save("camera", doc("newer")));
  const std::string torn = "{\"arkiosk_state\": 1, \"kind\": \"camera_calibration\", \"sch";
  write_raw("camera", torn);
  ASSERT_FALSE(store.load("camera", "camera_calibration"));

  auto done = store.set_aside("camera", "camera_calibration");
  ASSERT_TRUE(done) << done.error().message;
  EXPECT_NE(done->find("set aside as camera.json.corrupt-"), std::string::npos) << *done;
  EXPECT_NE(done->find("the last good version, saved "), std::string::npos) << *done;
  EXPECT_EQ(store.load("camera", "camera_calibration")->data.at("marker"), "good");
  EXPECT_FALSE(fs::exists(store.previous_path_of("camera"))) << "the last good version moved into place";
  // Nothing is lost: the torn bytes are kept as they were.
  std::vector<fs::path> aside;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().starts_with("camera.json.corrupt-")) aside.push_back(e.path());
  ASSERT_EQ(aside.size(), 1u);
  std::ifstream in(aside[0]);
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in), {}), torn);

  // Again, with no earlier version left: it is set aside under another name, and said.
  write_raw("camera", "garbage");
  done = store.set_aside("camera", "camera_calibration");
  ASSERT_TRUE(done);
  EXPECT_NE(done->find("no earlier version to put back"), std::string::npos) << *done;
  EXPECT_FALSE(store.exists("camera"));
  int kept = 0;
  for (const auto& e : fs::directory_iterator(dir)) kept += e.path().filename().string().starts_with("camera.json.corrupt-");
  EXPECT_EQ(kept, 2);
}

TEST_F(StateStoreTest, FilesAnotherUserCouldHaveWrittenAreRefused) {
  auto store = *StateStore::open(dir);
  ASSERT_TRUE(store.save("camera", doc("mine")));
  fs::permissions(store.path_of("camera"), fs::perms::others_write, fs::perm_options::add);
  auto loaded = store.load("camera", "camera_calibration");
  ASSERT_FALSE(loaded);
  EXPECT_EQ(loaded.error().code, Errc::permission);
  EXPECT_NE(loaded.error().message.find("camera.json is writable by every user (mode 0646)"), std::string::npos)
      << loaded.error().message;
  fs::permissions(store.path_of("camera"), fs::perms::others_write, fs::perm_options::remove);
  EXPECT_TRUE(store.load("camera", "camera_calibration"));

  fs::permissions(dir, fs::perms::others_write, fs::perm_options::add);
  auto reopened = StateStore::open(dir);
  ASSERT_FALSE(reopened);
  EXPECT_EQ(reopened.error().code, Errc::permission);
  EXPECT_NE(reopened.error().message.find("state directory"), std::string::npos) << reopened.error().message;
  fs::permissions(dir, fs::perms::others_write, fs::perm_options::remove);

  if (::geteuid() != 0) GTEST_SKIP() << "giving a file to another user needs root";
  ASSERT_EQ(::chown(store.path_of("camera").c_str(), 4242, 4242), 0);
  loaded = store.load("camera", "camera_calibration");
  ASSERT_FALSE(loaded);
  EXPECT_EQ(loaded.error().code, Errc::permission);
  EXPECT_NE(loaded.error().message.find("is owned by uid 4242"), std::string::npos) << loaded.error().message;
}

TEST_F(StateStoreTest, AKilledWriterLeavesTheOldOrTheNewDocumentNeverATornOne) {
  // Large documents, so that a kill often lands inside write() or fsync().
  const StateDocument a = doc("A", 10000), b = doc("B", 10000);
  auto first = *StateStore::open(dir);
  // Kill at a random instant within a few saves: how long a save takes depends on the
  // disk and the build (a sanitizer build is many times slower), so measure it.
  const auto started = std::chrono::steady_clock::now();
  ASSERT_TRUE(first.save("camera", b));
  ASSERT_TRUE(first.save("camera", a));
  const auto save_us = std::chrono::duration_cast<std::chrono::microseconds>(
                           std::chrono::steady_clock::now() - started)
                           .count() / 2;

  std::mt19937 rng(2026);
  std::uniform_int_distribution<long> delay_us(0, 4 * save_us + 2000);
  int seen_a = 0, seen_b = 0, killed_mid_save = 0;
  // At least 100 rounds, and more until a few kills have landed inside a save (between
  // creating the temporary file and renaming it), which is the case that matters.
  int round = 0;
  for (; round < 100 || (killed_mid_save < 3 && round < 2000); ++round) {
    const pid_t writer = ::fork();
    ASSERT_GE(writer, 0);
    if (writer == 0) {
      for (;;) {
        if (!first.save("camera", b) || !first.save("camera", a)) ::_exit(4);
      }
    }
    ::usleep(static_cast<useconds_t>(delay_us(rng)));
    ::kill(writer, SIGKILL);
    int status = 0;
    ::waitpid(writer, &status, 0);
    ASSERT_TRUE(WIFSIGNALED(status)) << "the writer stopped by itself: status " << status;
    if (!temp_files().empty()) ++killed_mid_save;

    auto store = StateStore::open(dir);  // also sweeps the dead writer's temp file
    ASSERT_TRUE(store);
    auto loaded = store->load("camera", "camera_calibration");
    ASSERT_TRUE(loaded) << "round " << round << ": " << loaded.error().message;
    if (loaded->data == a.data) {
      ++seen_a;
    } else if (loaded->data == b.data) {
      ++seen_b;
    } else {
      FAIL() << "round " << round << ": the document is neither the old nor the new one";
    }
    EXPECT_TRUE(temp_files().empty());
  }
  // The kills must really have landed at different points, or the test proves nothing.
  EXPECT_GT(seen_a, 0);
  EXPECT_GT(seen_b, 0);
  EXPECT_GE(killed_mid_save, 3);
  std::printf("torn-write test: one save takes %ld us; %d rounds: A kept %d, B kept %d, "
              "killed mid-save %d\n",
              static_cast<long>(save_us), round, seen_a, seen_b, killed_mid_save);
}

}  // namespace
}  // namespace arkiosk
