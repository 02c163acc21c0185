// The depth sources behind world::DepthSource: a file gives back the map that was
// written; a stereo rig whose cameras are already parallel gives Z = f B / d for a pair
// with a known shift; queries and files that do not fit are refused, naming them.
// (The registered models' source is tested in tests/render, the stereo rig on an
// unrectified pair in stereo_rig_test and tests/hil/stereo_rig_test.)
#include "arkiosk/world/depth_source.hpp"

#include <unistd.h>

#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "arkiosk/world/depth_map_io.hpp"

namespace arkiosk::world {
namespace {

class FileSource : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("arkiosk-depth-source-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
    map_.size = {9, 4};
    for (int i = 0; i < 36; ++i) map_.z_m.push_back(0.25f + 0.0771f * static_cast<float>(i));
    map_.z_m[5] = 0.0f;
    map_.z_m[6] = std::numeric_limits<float>::quiet_NaN();
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
  DepthMap map_;
};

TEST_F(FileSource, GivesTheWrittenMapForEveryQuery) {
  ASSERT_TRUE(write_depth_map(map_, dir_ / "d.akd"));
  auto source = FileDepthSource::open(dir_ / "d.akd", ImageSize{9, 4});
  ASSERT_TRUE(source) << source.error().message;
  DepthSource& s = **source;  // used through the interface
  EXPECT_NE(s.describe().find("d.akd"), std::string::npos);
  for (TimeNs t : {TimeNs{0}, TimeNs{5'000'000'000}}) {
    DepthQuery q;
    q.t_ns = t;
    q.T_world_camera = make_transform(rotation_from_rotvec(Vec3(0.1, 0.2, 0.3)), Vec3(1, 2, 3));
    auto d = s.depth(q);
    ASSERT_TRUE(d) << d.error().message;
    ASSERT_EQ(d->size.width, 9);
    ASSERT_EQ(d->size.height, 4);
    ASSERT_EQ(d->z_m.size(), map_.z_m.size());
    for (std::size_t i = 0; i < map_.z_m.size(); ++i) {
      if (std::isnan(map_.z_m[i])) EXPECT_TRUE(std::isnan(d->z_m[i])) << i;
      else EXPECT_EQ(d->z_m[i], map_.z_m[i]) << i;
    }
  }
}

TEST_F(FileSource, AMissingFileOrAnotherSizeIsRefused) {
  auto missing = FileDepthSource::open(dir_ / "none.png");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("none.png"), std::string::npos) << missing.error().message;
  ASSERT_TRUE(write_depth_map(map_, dir_ / "d.png"));
  auto other = FileDepthSource::open(dir_ / "d.png", ImageSize{640, 480});
  ASSERT_FALSE(other);
  EXPECT_NE(other.error().message.find("the depth map is 9x4 but the camera's images are 640x480"), std::string::npos)
      << other.error().message;
}

// Two parallel, identical pinhole cameras 10 cm apart: a rectified rig.
StereoRig parallel_rig(ImageSize size) {
  StereoRig rig;
  rig.size = size;
  rig.left.fx = rig.left.fy = 500;
  rig.left.cx = 0.5 * (size.width - 1);
  rig.left.cy = 0.5 * (size.height - 1);
  rig.right = rig.left;
  rig.T_right_left = make_transform(Quat::Identity(), Vec3(-0.1, 0, 0));  // right centre at +x 0.1 m
  return rig;
}

TEST(StereoSource, AParallelRigGivesFocalTimesBaselineOverDisparity) {
  // Random texture; the right camera sees it 20 px further left: a wall at f B / 20.
  const int w = 320, h = 200, shift = 20;
  std::mt19937 rng(11);
  std::vector<std::uint8_t> texture(static_cast<std::size_t>((w + shift) * h));
  for (auto& p : texture) p = static_cast<std::uint8_t>(rng() % 256);
  GreyImage left{{w, h}, {}}, right{{w, h}, {}};
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      left.px.push_back(texture[static_cast<std::size_t>(v * (w + shift) + u)]);
      right.px.push_back(texture[static_cast<std::size_t>(v * (w + shift) + u + shift)]);
    }
  StereoOptions o;
  o.max_disparity = 48;
  auto source = StereoDepthSource::create(parallel_rig({w, h}), o);
  ASSERT_TRUE(source) << source.error().message;
  EXPECT_NEAR((*source)->rectifier().baseline_m(), 0.1, 1e-9);
  DepthQuery q;
  q.left = &left;
  q.right = &right;
  auto d = (*source)->depth(q);
  ASSERT_TRUE(d) << d.error().message;
  const double truth = 500.0 * 0.1 / shift;
  std::size_t inside = 0, right_z = 0;
  for (int v = 10; v < h - 10; ++v)
    for (int u = 60; u < w - 10; ++u) {  // away from the empty border and the unsearched columns
      ++inside;
      right_z += std::abs(d->z_m[static_cast<std::size_t>(v * w + u)] - truth) < 0.01 * truth;
    }
  std::printf("%s: %zu of %zu pixels within 1 %% of %.4f m\n", (*source)->describe().c_str(), right_z, inside, truth);
  EXPECT_GE(static_cast<double>(right_z), 0.99 * static_cast<double>(inside));
}

TEST(StereoSource, AQueryWithoutFramesOrWithWrongSizesIsRefused) {
  auto source = StereoDepthSource::create(parallel_rig({160, 120}), StereoOptions{0, 32});
  ASSERT_TRUE(source) << source.error().message;
  DepthQuery q;
  auto d = (*source)->depth(q);
  ASSERT_FALSE(d);
  EXPECT_NE(d.error().message.find("must carry the left and right grey frames"), std::string::npos);
  const GreyImage good{{160, 120}, std::vector<std::uint8_t>(160 * 120)}, small{{80, 60}, std::vector<std::uint8_t>(80 * 60)};
  q.left = &good;
  q.right = &small;
  d = (*source)->depth(q);
  ASSERT_FALSE(d);
  EXPECT_NE(d.error().message.find("the right image is 80x60 but the rig's cameras are 160x120"), std::string::npos)
      << d.error().message;
  const GreyImage lying{{160, 120}, std::vector<std::uint8_t>(100)};
  q.right = &lying;
  d = (*source)->depth(q);
  ASSERT_FALSE(d);
  EXPECT_NE(d.error().message.find("holds 100 pixels"), std::string::npos) << d.error().message;
  // Options are checked when the source is made, not at the first frame.
  auto wide = StereoDepthSource::create(parallel_rig({160, 120}), StereoOptions{0, 160});
  ASSERT_FALSE(wide);
  EXPECT_NE(wide.error().message.find("within the image width"), std::string::npos);
}

}  // namespace
}  // namespace arkiosk::world
