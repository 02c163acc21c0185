// Light estimation from camera frames of known brightness and colour: uniform frames
// whose linear luminance is known, frames lit by the CIE's published illuminants A
// (2856 K) and D65 (6504 K) given by their chromaticities, in RGB and in YUV, with the
// virtual objects' pixels excluded, smoothed over time with the stated time constant.
#include "arkiosk/render/light_estimate.hpp"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "arkiosk/render/compositor.hpp"
#include "arkiosk/render/video_frame.hpp"

namespace arkiosk::render {
namespace {

std::uint8_t encode(double linear) {
  const double c = linear <= 0.0031308 ? 12.92 * linear : 1.055 * std::pow(linear, 1 / 2.4) - 0.055;
  return static_cast<std::uint8_t>(std::lround(std::clamp(c, 0.0, 1.0) * 255));
}

RgbImage uniform(const Vec3& linear, ImageSize size = {320, 240}) {
  RgbImage img{size, std::vector<std::uint8_t>(static_cast<std::size_t>(size.width * size.height) * 3)};
  for (std::size_t i = 0; i < img.rgb.size(); i += 3)
    for (int c = 0; c < 3; ++c) img.rgb[i + static_cast<std::size_t>(c)] = encode(linear[c]);
  return img;
}

// Linear sRGB of chromaticity (x, y) at luminance Y (IEC 61966-2-1's XYZ to sRGB matrix).
Vec3 from_chromaticity(double x, double y, double Y) {
  const Vec3 xyz(x / y * Y, Y, (1 - x - y) / y * Y);
  Mat3 m;
  m << 3.2406, -1.5372, -0.4986, -0.9689, 1.8758, 0.0415, 0.0557, -0.2040, 1.0570;
  return m * xyz;
}

TEST(LightEstimate, UniformFramesGiveTheirLuminance) {
  for (double y : {0.05, 0.18, 0.5}) {
    const RgbImage img = uniform(Vec3::Constant(y));
    auto s = measure_light(view_of(img), {});
    ASSERT_TRUE(s) << s.error().message;
    EXPECT_NEAR(s->luminance, y, 0.01 * y + 0.002) << "grey " << y;
    EXPECT_NEAR(s->temperature_k, 6504, 150) << "sRGB's white is D65";
    EXPECT_EQ(s->pixels, 40u * 30u);  // every 8th pixel of every 8th row
  }
}

TEST(LightEstimate, PublishedIlluminantsGiveTheirColourTemperature) {
  struct Illuminant { const char* name; double x, y, kelvin; };
  for (const Illuminant& i : {Illuminant{"A", 0.44757, 0.40745, 2856}, Illuminant{"D65", 0.31271, 0.32902, 6504},
                              Illuminant{"D50", 0.34567, 0.35850, 5003}}) {
    const RgbImage img = uniform(from_chromaticity(i.x, i.y, 0.2));
    auto s = measure_light(view_of(img), {});
    ASSERT_TRUE(s) << s.error().message;
    std::printf("illuminant %-3s: estimated %.0f K (published %.0f K), luminance %.3f\n", i.name, s->temperature_k,
                i.kelvin, s->luminance);
    EXPECT_NEAR(s->temperature_k, i.kelvin, 0.03 * i.kelvin) << i.name;
    EXPECT_NEAR(s->luminance, 0.2, 0.01) << i.name;
  }
}

TEST(LightEstimate, YuvFramesMeasureAsTheirRgb) {
  // Full-range BT.601 NV12 of a warm grey: Y, Cb, Cr from R'G'B' by the standard's weights.
  const ImageSize size{64, 48};
  const Vec3 srgb = Vec3(encode(0.3), encode(0.2), encode(0.1)) / 255.0;
  const double Y = 0.299 * srgb.x() + 0.587 * srgb.y() + 0.114 * srgb.z();
  const double cb = 0.5 + (srgb.z() - Y) / 1.772, cr = 0.5 + (srgb.x() - Y) / 1.402;
  std::vector<std::uint8_t> luma(static_cast<std::size_t>(size.width * size.height), static_cast<std::uint8_t>(std::lround(Y * 255)));
  std::vector<std::uint8_t> chroma(static_cast<std::size_t>(size.width * size.height / 2));
  for (std::size_t i = 0; i < chroma.size(); i += 2) {
    chroma[i] = static_cast<std::uint8_t>(std::lround(cb * 255));
    chroma[i + 1] = static_cast<std::uint8_t>(std::lround(cr * 255));
  }
  VideoFrame f;
  f.format = PixelFormat::nv12;
  f.size = size;
  f.range = YuvRange::full;
  f.planes[0] = {luma.data(), size.width};
  f.planes[1] = {chroma.data(), size.width};
  auto yuv = measure_light(f, {});
  auto rgb = measure_light(view_of(uniform(Vec3(0.3, 0.2, 0.1), size)), {});
  ASSERT_TRUE(yuv && rgb);
  EXPECT_NEAR(yuv->luminance, rgb->luminance, 0.01);
  EXPECT_NEAR(yuv->temperature_k, rgb->temperature_k, 100);
}

TEST(LightEstimate, ThePixelsOfVirtualObjectsAreLeftOut) {
  // A dark room with a bright patch where a virtual object will be drawn: leaving the
  // patch out gives the room's light.
  RgbImage img = uniform(Vec3::Constant(0.1));
  const ImageRect patch{100, 60, 120, 100};
  for (int y = patch.y; y < patch.y + patch.height; ++y)
    for (int x = patch.x; x < patch.x + patch.width; ++x)
      for (int c = 0; c < 3; ++c) img.rgb[static_cast<std::size_t>((y * 320 + x) * 3 + c)] = 255;
  const ImageRect excluded[] = {patch};
  auto with = measure_light(view_of(img), {});
  auto without = measure_light(view_of(img), excluded);
  ASSERT_TRUE(with && without);
  EXPECT_GT(with->luminance, 0.2);
  EXPECT_NEAR(without->luminance, 0.1, 0.002);
  const ImageRect everything[] = {{0, 0, 320, 240}};
  auto none = measure_light(view_of(img), everything);
  ASSERT_FALSE(none);
  EXPECT_NE(none.error().message.find("every pixel"), std::string::npos);
}

TEST(LightEstimate, ASingleStepReaches63PercentAfterTheTimeConstant) {
  LightEstimator e({0.5});
  LightSample dim{Vec3::Constant(0.18), 0.18, 6504, 1}, bright{Vec3::Constant(0.36), 0.36, 3000, 1};
  e.add(dim, 0);
  EXPECT_NEAR(e.scale(), 1.0, 1e-9);
  // 60 frames a second for one time constant.
  for (int i = 1; i <= 30; ++i) e.add(bright, static_cast<TimeNs>(i) * 1'000'000'000 / 60);
  const double expected = (0.18 + (0.36 - 0.18) * (1 - std::exp(-1.0))) / 0.18;
  EXPECT_NEAR(e.scale(), expected, 0.01);
  EXPECT_LT(e.temperature_k(), 6504);
  EXPECT_GT(e.temperature_k(), 3000);
}

TEST(LightEstimate, TheEstimateScalesAndTintsTheLighting) {
  Lighting base;
  LightEstimator e;
  EXPECT_EQ(e.apply(base).ambient, base.ambient) << "nothing before the first frame";
  e.add({Vec3::Constant(0.09), 0.09, 6504, 1}, 0);  // half the reference, white
  const Lighting half = e.apply(base);
  EXPECT_NEAR(half.ambient.x(), 0.5, 0.01);
  EXPECT_NEAR(half.ambient.z(), 0.5, 0.01);
  EXPECT_NEAR(half.light.y(), 0.5 * base.light.y(), 0.02);
  const Lighting warm = fixed_light(base, 1.0, 2856);
  EXPECT_GT(warm.ambient.x(), 1.2 * warm.ambient.z()) << "tungsten is redder than blue";
  EXPECT_NEAR(0.2126 * warm.ambient.x() + 0.7152 * warm.ambient.y() + 0.0722 * warm.ambient.z(), 1.0, 0.01)
      << "a tint keeps the luminance";
}

}  // namespace
}  // namespace arkiosk::render
