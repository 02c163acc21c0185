// Camera frames into the compositor: the YUV->RGB map against published reference
// colours, NV12 and I420 (with padded strides) converted in the shader against OpenCV's
// own conversion, layout errors named, and the dmabuf import path: its EGL attribute
// list, and a clear refusal where EGL does not offer EGL_EXT_image_dma_buf_import.
#include "arkiosk/render/video_frame.hpp"

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <array>
#include <cmath>
#include <random>

#include <opencv2/imgproc.hpp>

#include "render_truth.hpp"

namespace arkiosk::render {
namespace {

using namespace test;

std::array<double, 3> to_rgb(YuvMatrix m, YuvRange r, double y, double cb, double cr) {
  const YuvToRgb map = yuv_to_rgb(m, r);
  const double in[3] = {y / 255.0 - map.offset[0], cb / 255.0 - map.offset[1], cr / 255.0 - map.offset[2]};
  std::array<double, 3> out{};
  for (int row = 0; row < 3; ++row)
    for (int col = 0; col < 3; ++col) out[row] += map.matrix[static_cast<std::size_t>(3 * row + col)] * in[col];
  for (double& c : out) c = 255.0 * c;
  return out;
}

void expect_rgb(const std::array<double, 3>& got, double r, double g, double b, const char* what) {
  // The published codes are rounded to integers: 1.5 of 255 is that rounding, amplified.
  EXPECT_NEAR(got[0], r, 1.5) << what;
  EXPECT_NEAR(got[1], g, 1.5) << what;
  EXPECT_NEAR(got[2], b, 1.5) << what;
}

TEST(VideoFrame, TheYuvMapsGiveThePublishedReferenceColours) {
  // ITU-R BT.601 / BT.709 75 %- and 100 %-bar values (limited range, 8 bit).
  expect_rgb(to_rgb(YuvMatrix::bt601, YuvRange::limited, 235, 128, 128), 255, 255, 255, "601 white");
  expect_rgb(to_rgb(YuvMatrix::bt601, YuvRange::limited, 16, 128, 128), 0, 0, 0, "601 black");
  expect_rgb(to_rgb(YuvMatrix::bt601, YuvRange::limited, 81, 90, 240), 255, 0, 0, "601 red");
  expect_rgb(to_rgb(YuvMatrix::bt601, YuvRange::limited, 145, 54, 34), 0, 255, 0, "601 green");
  expect_rgb(to_rgb(YuvMatrix::bt709, YuvRange::limited, 63, 102, 240), 255, 0, 0, "709 red");
  expect_rgb(to_rgb(YuvMatrix::bt709, YuvRange::limited, 173, 42, 26), 0, 255, 0, "709 green");
  expect_rgb(to_rgb(YuvMatrix::bt709, YuvRange::limited, 32, 240, 118), 0, 0, 255, "709 blue");
  // Full range (JPEG, sYCC): Y 0..255, chroma around 128.
  expect_rgb(to_rgb(YuvMatrix::bt601, YuvRange::full, 76, 85, 255), 254, 0, 0, "601 full red");
  expect_rgb(to_rgb(YuvMatrix::bt601, YuvRange::full, 255, 128, 128), 255, 255, 255, "601 full white");
}

TEST(VideoFrame, BadLayoutsAreNamed) {
  std::vector<std::uint8_t> bytes(64 * 48 * 3);
  VideoFrame f;
  f.format = PixelFormat::nv12;
  f.size = {63, 48};
  f.planes[0] = {bytes.data(), 64};
  f.planes[1] = {bytes.data() + 64 * 48, 64};
  auto r = check_video_frame(f);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("even width"), std::string::npos) << r.error().message;
  f.size = {64, 48};
  EXPECT_TRUE(check_video_frame(f));
  f.planes[1].stride = 32;  // NV12 chroma rows hold 32 pairs: 64 bytes
  r = check_video_frame(f);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("plane 1: stride 32"), std::string::npos) << r.error().message;
  f.planes[1] = {};
  r = check_video_frame(f);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("plane 1 is missing"), std::string::npos) << r.error().message;
  VideoFrame rgb;
  rgb.size = {64, 48};
  rgb.planes[0] = {bytes.data(), 64 * 3 + 1};
  r = check_video_frame(rgb);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("whole number of pixels"), std::string::npos) << r.error().message;
}

TEST(VideoFrame, DmabufAttributesNameEveryPlane) {
  VideoFrame f;
  f.format = PixelFormat::nv12;
  f.size = {1280, 720};
  f.dmabuf[0] = {11, 0, 1280};
  f.dmabuf[1] = {11, 1280 * 720, 1280};
  f.matrix = YuvMatrix::bt709;
  f.range = YuvRange::full;
  f.modifier = 0;  // DRM_FORMAT_MOD_LINEAR
  auto a = dmabuf_image_attributes(f, false);
  ASSERT_TRUE(a) << a.error().message;
  auto value = [&](const std::vector<std::int32_t>& list, std::int32_t key) -> std::optional<std::int32_t> {
    for (std::size_t i = 0; i + 1 < list.size(); i += 2)
      if (list[i] == key) return list[i + 1];
    return std::nullopt;
  };
  EXPECT_EQ(a->back(), EGL_NONE);
  EXPECT_EQ(a->size() % 2, 1u);
  EXPECT_EQ(value(*a, EGL_WIDTH), 1280);
  EXPECT_EQ(value(*a, EGL_LINUX_DRM_FOURCC_EXT), 0x3231564e);  // 'NV12'
  EXPECT_EQ(value(*a, EGL_DMA_BUF_PLANE1_OFFSET_EXT), 1280 * 720);
  EXPECT_EQ(value(*a, EGL_DMA_BUF_PLANE1_PITCH_EXT), 1280);
  EXPECT_FALSE(value(*a, EGL_DMA_BUF_PLANE2_FD_EXT));
  EXPECT_EQ(value(*a, EGL_YUV_COLOR_SPACE_HINT_EXT), EGL_ITU_REC709_EXT);
  EXPECT_EQ(value(*a, EGL_SAMPLE_RANGE_HINT_EXT), EGL_YUV_FULL_RANGE_EXT);
  EXPECT_FALSE(value(*a, EGL_DMA_BUF_PLANE0_MODIFIER_LO_EXT));
  auto m = dmabuf_image_attributes(f, true);
  ASSERT_TRUE(m);
  EXPECT_EQ(value(*m, EGL_DMA_BUF_PLANE0_MODIFIER_LO_EXT), 0);
  EXPECT_EQ(value(*m, EGL_DMA_BUF_PLANE1_MODIFIER_HI_EXT), 0);
  f.modifier = 0x00ffffffffffffffULL;  // implicit layout: no modifier attributes at all
  auto implicit = dmabuf_image_attributes(f, true);
  ASSERT_TRUE(implicit);
  EXPECT_FALSE(value(*implicit, EGL_DMA_BUF_PLANE0_MODIFIER_LO_EXT));
  f.modifier = (std::uint64_t{1} << 56) | 1;  // a vendor's tiled layout
  auto tiled = dmabuf_image_attributes(f, false);
  ASSERT_FALSE(tiled);
  EXPECT_NE(tiled.error().message.find("EGL_EXT_image_dma_buf_import_modifiers"), std::string::npos);
  EXPECT_TRUE(dmabuf_image_attributes(f, true));
  f.dmabuf[1].fd = -1;
  EXPECT_FALSE(dmabuf_image_attributes(f, true));
}

// An image with smooth gradients and fine detail, in RGB.
cv::Mat test_image(ImageSize size) {
  cv::Mat rgb(size.height, size.width, CV_8UC3);
  std::mt19937 rng(3);
  for (int v = 0; v < size.height; ++v)
    for (int u = 0; u < size.width; ++u) {
      auto& p = rgb.at<cv::Vec3b>(v, u);
      p[0] = static_cast<std::uint8_t>(255 * u / size.width);
      p[1] = static_cast<std::uint8_t>(255 * v / size.height);
      p[2] = static_cast<std::uint8_t>(rng() % 256);
    }
  return rgb;
}

// Copies plane rows into a buffer with `pad` spare bytes a row, as camera buffers are.
struct Padded {
  std::vector<std::uint8_t> bytes;
  int stride;
};
Padded pad_rows(const std::uint8_t* data, int row_bytes, int rows, int pad) {
  Padded p{std::vector<std::uint8_t>(static_cast<std::size_t>((row_bytes + pad) * rows), 0xAB), row_bytes + pad};
  for (int r = 0; r < rows; ++r)
    std::copy_n(data + r * row_bytes, row_bytes, p.bytes.data() + r * p.stride);
  return p;
}

// The largest difference in any channel between a read-back (RGBA rows) and an RGB picture.
int worst_difference(const std::vector<std::uint8_t>& rgba, const cv::Mat& expected) {
  int worst = 0;
  for (int row = 0; row < expected.rows; ++row)
    for (int col = 0; col < expected.cols; ++col)
      for (int ch = 0; ch < 3; ++ch)
        worst = std::max(worst, std::abs(rgba[4 * static_cast<std::size_t>(row * expected.cols + col) + ch] -
                                         expected.at<cv::Vec3b>(row, col)[ch]));
  return worst;
}

TEST_F(Render, Nv12AndI420AreConvertedAsOpenCvConvertsThem) {
  const ImageSize size{320, 240};
  const cv::Mat rgb = test_image(size);
  cv::Mat i420;  // Y, then U, then V planes; OpenCV uses BT.601 limited range
  cv::cvtColor(rgb, i420, cv::COLOR_RGB2YUV_I420);
  const int w = size.width, h = size.height;
  const std::uint8_t* y = i420.data;
  const std::uint8_t* u = y + w * h;
  const std::uint8_t* v = u + w * h / 4;
  std::vector<std::uint8_t> uv(static_cast<std::size_t>(w * h / 2));  // NV12's interleaved chroma
  for (int i = 0; i < w * h / 4; ++i) {
    uv[static_cast<std::size_t>(2 * i)] = u[i];
    uv[static_cast<std::size_t>(2 * i + 1)] = v[i];
  }
  cv::Mat nv12(h * 3 / 2, w, CV_8UC1);
  std::copy_n(y, w * h, nv12.data);
  std::copy(uv.begin(), uv.end(), nv12.data + w * h);
  cv::Mat expected_i420, expected_nv12;
  cv::cvtColor(i420, expected_i420, cv::COLOR_YUV2RGB_I420);
  cv::cvtColor(nv12, expected_nv12, cv::COLOR_YUV2RGB_NV12);

  const Padded py = pad_rows(y, w, h, 64), puv = pad_rows(uv.data(), w, h / 2, 32);
  const Padded pu = pad_rows(u, w / 2, h / 2, 16), pv = pad_rows(v, w / 2, h / 2, 48);
  VideoFrame f_nv12, f_i420;
  f_nv12.format = PixelFormat::nv12;
  f_nv12.size = size;
  f_nv12.planes = {VideoPlane{py.bytes.data(), py.stride}, VideoPlane{puv.bytes.data(), puv.stride}, VideoPlane{}};
  f_i420.format = PixelFormat::i420;
  f_i420.size = size;
  f_i420.planes = {VideoPlane{py.bytes.data(), py.stride}, VideoPlane{pu.bytes.data(), pu.stride},
                   VideoPlane{pv.bytes.data(), pv.stride}};

  auto c = compositor(size);
  ASSERT_TRUE(c);
  for (const auto& [frame, expected, name] : {std::tuple{&f_nv12, &expected_nv12, "NV12"},
                                              std::tuple{&f_i420, &expected_i420, "I420"}}) {
    Frame f;
    f.occlusion = Occlusion::none;
    f.video = *frame;
    ASSERT_TRUE(c->render(f));
    const int worst = worst_difference(c->read_rgba(), *expected);
    std::printf("%s (padded strides) against cv::cvtColor: worst %d of 255\n", name, worst);
    EXPECT_LE(worst, 2) << name;  // OpenCV rounds in fixed point, the shader in float
  }
}

// A webcam's YUYV (Y0 Cb Y1 Cr per pixel pair), sampled by the shader one RGBA texel a
// pair, against OpenCV's own YUY2 conversion (BT.601, limited range), with a padded stride.
TEST_F(Render, YuyvIsConvertedAsOpenCvConvertsIt) {
  const ImageSize size{320, 240};
  const int w = size.width, h = size.height;
  cv::Mat yuyv(h, w, CV_8UC2);
  for (int row = 0; row < h; ++row)
    for (int col = 0; col < w; ++col) {
      const int pair = col / 2;
      yuyv.at<cv::Vec2b>(row, col) = {std::uint8_t(16 + (row * 3 + col * 5) % 220),  // Y
                                      std::uint8_t(col % 2 == 0 ? 16 + (pair * 7 + row) % 225     // Cb
                                                                : 16 + (pair * 3 + row * 2) % 225)};  // Cr
    }
  cv::Mat expected;
  cv::cvtColor(yuyv, expected, cv::COLOR_YUV2RGB_YUY2);
  const Padded padded = pad_rows(yuyv.data, w * 2, h, 64);
  VideoFrame f_yuyv;
  f_yuyv.format = PixelFormat::yuyv;
  f_yuyv.size = size;
  f_yuyv.planes[0] = {padded.bytes.data(), padded.stride};
  auto c = compositor(size);
  ASSERT_TRUE(c);
  Frame f;
  f.occlusion = Occlusion::none;
  f.video = f_yuyv;
  ASSERT_TRUE(c->render(f));
  const int worst = worst_difference(c->read_rgba(), expected);
  std::printf("YUYV (padded stride) against cv::cvtColor: worst %d of 255\n", worst);
  EXPECT_LE(worst, 2);  // OpenCV rounds in fixed point, the shader in float
  // A stride that is not a whole number of pixel pairs is refused, naming it.
  f_yuyv.planes[0].stride = w * 2 + 2;
  f.video = f_yuyv;
  const auto bad = c->render(f);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("not a whole number of pixel pairs"), std::string::npos) << bad.error().message;
}

TEST_F(Render, DmabufFramesAreRefusedClearlyWhereEglCannotImportThem) {
  auto c = compositor({64, 48});
  ASSERT_TRUE(c);
  // Mesa's surfaceless llvmpipe offers no dmabuf import (no DRM device): the compositor
  // must say so rather than claim it.
  if (gl_->has_extension("EGL_EXT_image_dma_buf_import")) GTEST_SKIP() << "this EGL imports dmabufs";
  EXPECT_FALSE(c->dmabuf_import());
  VideoFrame v;
  v.format = PixelFormat::nv12;
  v.size = {64, 48};
  v.dmabuf[0] = {0, 0, 64};
  v.dmabuf[1] = {0, 64 * 48, 64};
  Frame f;
  f.occlusion = Occlusion::none;
  f.video = v;
  const auto r = c->render(f);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("EGL_EXT_image_dma_buf_import"), std::string::npos) << r.error().message;
  EXPECT_EQ(c->video_path().imported + c->video_path().uploaded, 0u);
}

// A dmabuf frame that is mapped as well (what the libcamera source hands out) is drawn
// from its planes where EGL cannot import it, exactly as the same frame in memory is.
TEST_F(Render, AMappedDmabufFrameIsUploadedWhereEglCannotImportIt) {
  const ImageSize size{64, 48};
  auto c = compositor(size);
  ASSERT_TRUE(c);
  if (c->dmabuf_import()) GTEST_SKIP() << "this EGL imports dmabufs";
  std::vector<std::uint8_t> nv12(64 * 48 * 3 / 2);
  for (std::size_t i = 0; i < nv12.size(); ++i) nv12[i] = std::uint8_t(i < 64 * 48 ? i % 64 * 3 + 16 : 128 + i % 7);
  VideoFrame memory;
  memory.format = PixelFormat::nv12;
  memory.size = size;
  memory.planes[0] = {nv12.data(), 64};
  memory.planes[1] = {nv12.data() + 64 * 48, 64};
  VideoFrame both = memory;
  both.dmabuf[0] = {0, 0, 64};  // an open fd: the import is never tried here
  both.dmabuf[1] = {0, 64 * 48, 64};
  Frame f;
  f.occlusion = Occlusion::none;
  f.video = memory;
  ASSERT_TRUE(c->render(f));
  const auto from_memory = c->read_rgba();
  f.video = both;
  const auto r = c->render(f);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(c->read_rgba(), from_memory);
  EXPECT_EQ(c->video_path().uploaded, 2u);
  EXPECT_EQ(c->video_path().imported, 0u);
  // A mapping whose rows are not whole pixels cannot be uploaded: without an import the
  // frame is refused, naming the extension (a camera's padded RGB rows still open).
  std::vector<std::uint8_t> rgb_rows(static_cast<std::size_t>((64 * 3 + 2) * 48), 0x40);
  VideoFrame padded_rgb;
  padded_rgb.format = PixelFormat::rgb24;
  padded_rgb.size = size;
  padded_rgb.planes[0] = {rgb_rows.data(), 64 * 3 + 2};
  padded_rgb.dmabuf[0] = {0, 0, 64 * 3 + 2};
  EXPECT_TRUE(check_video_frame(padded_rgb));
  f.video = padded_rgb;
  const auto unaligned = c->render(f);
  ASSERT_FALSE(unaligned);
  EXPECT_NE(unaligned.error().message.find("EGL_EXT_image_dma_buf_import"), std::string::npos) << unaligned.error().message;
  // A dmabuf frame whose mapped planes are malformed is refused, naming the plane.
  both.planes[1].stride = 32;
  f.video = both;
  const auto bad = c->render(f);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("plane 1: stride 32"), std::string::npos) << bad.error().message;
}

}  // namespace
}  // namespace arkiosk::render
