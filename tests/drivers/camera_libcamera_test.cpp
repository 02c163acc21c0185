// The libcamera backend where no camera is attached (CI, a desktop): format names, option
// errors, and enumeration through the real libcamera. Streaming needs the box's camera
// (docs/camera.md, "libcamera").
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "arkiosk/camera/libcamera_source.hpp"

namespace arkiosk::camera {
namespace {

std::string open_error(const LibcameraOptions& options) {
  auto source = open_libcamera(options);
  EXPECT_FALSE(source) << "a camera opened: " << (*source)->describe();
  return source ? std::string() : source.error().message;
}

PixelFormat delivered(const std::string& name) { return parse_camera_format(name).value().delivered; }
CameraWire wire(const std::string& name) { return parse_camera_format(name).value().wire; }

TEST(CameraLibcameraFormat, NamesAreLibcamerasInAnyCase) {
  EXPECT_EQ(delivered("NV12"), PixelFormat::nv12);
  EXPECT_EQ(delivered("nv12"), PixelFormat::nv12);
  EXPECT_EQ(delivered("YUV420"), PixelFormat::i420);
  EXPECT_EQ(delivered("yuv420"), PixelFormat::i420);
  EXPECT_EQ(delivered("I420"), PixelFormat::i420);
  EXPECT_EQ(delivered("BGR888"), PixelFormat::rgb24);
  EXPECT_EQ(delivered("bgr888"), PixelFormat::rgb24);
  for (const char* name : {"NV12", "YUV420", "BGR888"}) EXPECT_EQ(wire(name), CameraWire::direct) << name;
}

// A webcam's YUYV the renderer samples as it comes; its MJPEG is decoded on the CPU.
TEST(CameraLibcameraFormat, AWebcamsYuyvComesAsItIsAndItsMjpegAsRgb24) {
  EXPECT_EQ(wire("YUYV"), CameraWire::direct);
  EXPECT_EQ(delivered("yuyv"), PixelFormat::yuyv);
  EXPECT_EQ(wire("mjpeg"), CameraWire::mjpeg);
  EXPECT_EQ(delivered("MJPEG"), PixelFormat::rgb24);
}

// libcamera's RGB888 is B,G,R in memory: taking it for our R,G,B would swap red and blue.
TEST(CameraLibcameraFormat, Rgb888IsRefusedPointingToBgr888) {
  auto f = parse_camera_format("rgb888");
  ASSERT_FALSE(f);
  EXPECT_EQ(f.error().code, Errc::invalid_argument);
  EXPECT_NE(f.error().message.find("B,G,R in memory"), std::string::npos) << f.error().message;
  EXPECT_NE(f.error().message.find("ask for BGR888"), std::string::npos) << f.error().message;
}

TEST(CameraLibcameraFormat, AnUnknownNameIsNamedWithTheChoices) {
  auto f = parse_camera_format("H264");
  ASSERT_FALSE(f);
  EXPECT_EQ(f.error().code, Errc::invalid_argument);
  EXPECT_EQ(f.error().message, "camera format 'H264' is not supported; use one of NV12, YUV420, BGR888, YUYV, "
                               "MJPEG (YUV420 is I420; BGR888 is R,G,B in memory; YUYV and MJPEG are a USB webcam's, "
                               "MJPEG decoded on the CPU)");
  EXPECT_FALSE(parse_camera_format(""));
}

// The camera a configuration names, among those libcamera lists: by id first, then by
// index; an unknown one is refused naming those attached.
TEST(CameraChoice, ByIdThenByIndexAndAnUnknownOneNamesThoseAttached) {
  const std::vector<std::string> ids = {"/base/soc/i2c0mux/i2c@1/imx219@10", "\\_SB_.PCI0-2:1.0-0c45:6366", "7"};
  EXPECT_EQ(choose_camera(ids, "/base/soc/i2c0mux/i2c@1/imx219@10").value(), 0u);
  EXPECT_EQ(choose_camera(ids, "1").value(), 1u);
  EXPECT_EQ(choose_camera(ids, "7").value(), 2u) << "an id that looks like an index is the id";
  for (const char* bad : {"3", "-1", "1x", "", "imx477"}) {
    auto r = choose_camera(ids, bad);
    ASSERT_FALSE(r) << bad;
    EXPECT_EQ(r.error().code, Errc::not_found);
    EXPECT_NE(r.error().message.find(std::string("no camera '") + bad + "'"), std::string::npos) << r.error().message;
    EXPECT_NE(r.error().message.find("0: /base/soc/i2c0mux/i2c@1/imx219@10, 1: "), std::string::npos)
        << r.error().message;
  }
  auto none = choose_camera({}, "0");
  ASSERT_FALSE(none);
  EXPECT_EQ(none.error().message, "no camera is attached (libcamera found none)");
}

#ifdef ARKIOSK_TEST_WITH_LIBCAMERA

// The options are checked before libcamera is asked for a camera, so their errors show
// here too, naming the value.
TEST(CameraLibcamera, BadOptionsAreNamedBeforeAnyCameraIsLookedFor) {
  LibcameraOptions o;
  o.format = "H264";
  EXPECT_NE(open_error(o).find("camera format 'H264' is not supported"), std::string::npos);
  EXPECT_EQ(open_libcamera(o).error().code, Errc::invalid_argument);

  o = {};
  o.size = {1279, 720};
  EXPECT_EQ(open_error(o), "camera size 1279x720: NV12 needs an even width and height");

  o = {};
  o.size = {0, 720};
  EXPECT_NE(open_error(o).find("camera size 0x720 is empty"), std::string::npos);
  o = {};
  o.fps = 0;
  EXPECT_NE(open_error(o).find("camera fps"), std::string::npos);
  o = {};
  o.buffers = 1;
  EXPECT_NE(open_error(o).find("camera buffers 1 must be 2 to 32"), std::string::npos);
}

TEST(CameraLibcamera, NoCameraIsAnEmptyListNotAnError) {
  auto cameras = list_cameras();
  ASSERT_TRUE(cameras) << cameras.error().message;
  if (!cameras->empty()) GTEST_SKIP() << "this machine has a camera: " << cameras->front().id;
  EXPECT_TRUE(cameras->empty());
}

TEST(CameraLibcamera, OpeningWithoutACameraSaysNoneIsAttached) {
  auto cameras = list_cameras();
  ASSERT_TRUE(cameras) << cameras.error().message;
  if (!cameras->empty()) GTEST_SKIP() << "this machine has a camera: " << cameras->front().id;
  for (const char* id : {"0", "imx219 /base/soc"}) {
    LibcameraOptions o;
    o.camera = id;
    EXPECT_EQ(open_error(o), "no camera is attached (libcamera found none)") << id;
    EXPECT_EQ(open_libcamera(o).error().code, Errc::not_found) << id;
  }
}

// libcamera 0.0.3 aborts the process when two CameraManagers exist at once: listing from
// several threads must share one.
TEST(CameraLibcamera, ListingFromSeveralThreadsSharesOneManager) {
  std::vector<std::thread> threads;
  std::vector<int> ok(4, 0);
  for (std::size_t t = 0; t < ok.size(); ++t) {
    threads.emplace_back([&ok, t] {
      for (int i = 0; i < 3; ++i) ok[t] += list_cameras() ? 1 : 0;
    });
  }
  for (auto& t : threads) t.join();
  for (int n : ok) EXPECT_EQ(n, 3);
}

#else

TEST(CameraLibcamera, ABuildWithoutLibcameraSaysHowToGetIt) {
  const std::string why = "built without libcamera support (install libcamera-dev, configure with "
                          "-DARKIOSK_WITH_LIBCAMERA=ON)";
  ASSERT_FALSE(list_cameras());
  EXPECT_EQ(list_cameras().error().message, why);
  EXPECT_EQ(open_error({}), why);
}

#endif

}  // namespace
}  // namespace arkiosk::camera
