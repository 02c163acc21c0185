// Depth-map files: both formats round-trip (PNG to the millimetre, .akd exactly, no-data
// pixels staying no-data), and damaged or foreign files are refused naming the file.
#include "arkiosk/world/depth_map_io.hpp"

#include <cmath>
#include <fstream>
#include <limits>

#include <gtest/gtest.h>
#include <unistd.h>

namespace arkiosk::world {
namespace {

class DepthFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("arkiosk-depth-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
    map_.size = {7, 5};
    for (int i = 0; i < 35; ++i) map_.z_m.push_back(0.5f + 0.123456f * static_cast<float>(i));
    map_.z_m[3] = 0.0f;
    map_.z_m[4] = std::numeric_limits<float>::quiet_NaN();
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
  DepthMap map_;
};

TEST_F(DepthFiles, AkdRoundTripsExactly) {
  ASSERT_TRUE(write_depth_map(map_, dir_ / "d.akd"));
  const auto back = read_depth_map(dir_ / "d.akd");
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->size.width, 7);
  for (std::size_t i = 0; i < map_.z_m.size(); ++i) {
    if (std::isnan(map_.z_m[i])) EXPECT_TRUE(std::isnan(back->z_m[i]));
    else EXPECT_EQ(back->z_m[i], map_.z_m[i]);
  }
}

TEST_F(DepthFiles, PngRoundTripsToTheMillimetreAndKeepsNoData) {
  ASSERT_TRUE(write_depth_map(map_, dir_ / "d.png"));
  const auto back = read_depth_map(dir_ / "d.png");
  ASSERT_TRUE(back) << back.error().message;
  for (std::size_t i = 0; i < map_.z_m.size(); ++i) {
    if (!(map_.z_m[i] > 0)) EXPECT_EQ(back->z_m[i], 0.0f) << i;  // NaN and 0 are both no data
    else EXPECT_NEAR(back->z_m[i], map_.z_m[i], 0.0005) << i;
  }
}

TEST_F(DepthFiles, DamagedAndForeignFilesAreRefused) {
  ASSERT_TRUE(write_depth_map(map_, dir_ / "d.akd"));
  std::filesystem::resize_file(dir_ / "d.akd", 100);
  auto r = read_depth_map(dir_ / "d.akd");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("does not match the file's length"), std::string::npos) << r.error().message;
  { std::ofstream(dir_ / "x.akd") << "not a depth map at all"; }
  r = read_depth_map(dir_ / "x.akd");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("no AKDEPTH header"), std::string::npos);
  std::string future = "AKDEPTH";
  future.push_back(2);
  future.append(8, '\0');
  { std::ofstream(dir_ / "v2.akd", std::ios::binary) << future; }
  r = read_depth_map(dir_ / "v2.akd");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::version);
  { std::ofstream(dir_ / "rgb.png") << "\x89PNG"; }
  r = read_depth_map(dir_ / "rgb.png");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("16-bit greyscale"), std::string::npos);
  EXPECT_FALSE(write_depth_map(map_, dir_ / "d.tiff"));
  EXPECT_FALSE(std::filesystem::exists(dir_ / "d.tiff"));
}

}  // namespace
}  // namespace arkiosk::world
