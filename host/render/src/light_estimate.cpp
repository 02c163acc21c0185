#include "arkiosk/render/light_estimate.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "arkiosk/render/compositor.hpp"
#include "arkiosk/render/video_frame.hpp"

namespace arkiosk::render {
namespace {

double srgb_to_linear(double c) { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); }

const std::array<double, 256>& srgb_table() {
  static const std::array<double, 256> table = [] {
    std::array<double, 256> t{};
    for (int i = 0; i < 256; ++i) t[static_cast<std::size_t>(i)] = srgb_to_linear(i / 255.0);
    return t;
  }();
  return table;
}

// IEC 61966-2-1: linear sRGB to CIE XYZ, and back.
const Mat3& rgb_to_xyz() {
  static const Mat3 m = (Mat3() << 0.4124, 0.3576, 0.1805, 0.2126, 0.7152, 0.0722, 0.0193, 0.1192, 0.9505).finished();
  return m;
}

// The pixel's sRGB bytes, from whichever layout the frame has (YUV through its matrix).
std::array<std::uint8_t, 3> srgb_at(const VideoFrame& f, int x, int y, const YuvToRgb& yuv) {
  const auto row = [&](int plane, int r) { return f.planes[static_cast<std::size_t>(plane)].data + static_cast<std::ptrdiff_t>(r) * f.planes[static_cast<std::size_t>(plane)].stride; };
  std::uint8_t Y = 0, U = 128, V = 128;
  switch (f.format) {
    case PixelFormat::rgb24: {
      const std::uint8_t* p = row(0, y) + 3 * x;
      return {p[0], p[1], p[2]};
    }
    case PixelFormat::nv12:
      Y = row(0, y)[x];
      U = row(1, y / 2)[(x / 2) * 2];
      V = row(1, y / 2)[(x / 2) * 2 + 1];
      break;
    case PixelFormat::i420:
      Y = row(0, y)[x];
      U = row(1, y / 2)[x / 2];
      V = row(2, y / 2)[x / 2];
      break;
    case PixelFormat::yuyv: {
      const std::uint8_t* p = row(0, y) + (x / 2) * 4;
      Y = p[(x % 2) * 2];
      U = p[1];
      V = p[3];
      break;
    }
  }
  const float in[3] = {Y / 255.0f - yuv.offset[0], U / 255.0f - yuv.offset[1], V / 255.0f - yuv.offset[2]};
  std::array<std::uint8_t, 3> out{};
  for (std::size_t i = 0; i < 3; ++i) {
    const float c = yuv.matrix[3 * i] * in[0] + yuv.matrix[3 * i + 1] * in[1] + yuv.matrix[3 * i + 2] * in[2];
    out[i] = static_cast<std::uint8_t>(std::lround(std::clamp(c, 0.0f, 1.0f) * 255.0f));
  }
  return out;
}

}  // namespace

Result<LightSample> measure_light(const VideoFrame& frame, std::span<const ImageRect> exclude, int step) {
  if (frame.planes[0].data == nullptr) return fail(Errc::invalid_argument, "light estimate: the frame's planes are not mapped");
  if (auto ok = check_video_frame(frame); !ok) return tl::unexpected(ok.error());
  step = std::max(step, 1);
  const YuvToRgb yuv = yuv_to_rgb(frame.matrix, frame.range);
  const auto& table = srgb_table();
  Vec3 sum = Vec3::Zero();
  std::size_t n = 0;
  for (int y = step / 2; y < frame.size.height; y += step)
    for (int x = step / 2; x < frame.size.width; x += step) {
      if (std::any_of(exclude.begin(), exclude.end(), [&](const ImageRect& r) { return r.contains(x, y); })) continue;
      const auto c = srgb_at(frame, x, y, yuv);
      sum += Vec3(table[c[0]], table[c[1]], table[c[2]]);
      ++n;
    }
  if (n == 0) return fail(Errc::invalid_argument, "light estimate: every pixel is covered by a virtual object");
  LightSample s;
  s.linear_rgb = sum / static_cast<double>(n);
  s.luminance = (rgb_to_xyz() * s.linear_rgb).y();
  s.temperature_k = colour_temperature(s.linear_rgb);
  s.pixels = n;
  return s;
}

double colour_temperature(const Vec3& linear_rgb) {
  const Vec3 xyz = rgb_to_xyz() * linear_rgb;
  const double total = xyz.sum();
  if (!(total > 1e-9)) return 6504.0;  // black has no colour: call it white
  const double x = xyz.x() / total, y = xyz.y() / total;
  const double n = (x - 0.3320) / (0.1858 - y);
  return std::clamp(449.0 * n * n * n + 3525.0 * n * n + 6823.3 * n + 5520.33, 1500.0, 15000.0);
}

Vec3 planckian_rgb(double kelvin) {
  const double t = std::clamp(kelvin, 1667.0, 25000.0);
  const double k = 1e3 / t;  // Kim, Kang, Lee, et al. (2002)
  const double x = t <= 4000 ? -0.2661239 * k * k * k - 0.2343589 * k * k + 0.8776956 * k + 0.179910
                             : -3.0258469 * k * k * k + 2.1070379 * k * k + 0.2226347 * k + 0.240390;
  const double y = t <= 2222   ? -1.1063814 * x * x * x - 1.34811020 * x * x + 2.18555832 * x - 0.20219683
                   : t <= 4000 ? -0.9549476 * x * x * x - 1.37418593 * x * x + 2.09137015 * x - 0.16748867
                               : 3.0817580 * x * x * x - 5.87338670 * x * x + 3.75112997 * x - 0.37001483;
  const Vec3 xyz(x / y, 1.0, (1.0 - x - y) / y);
  return (rgb_to_xyz().inverse() * xyz).cwiseMax(0.0);  // luminance (Y) 1
}

void LightEstimator::add(const LightSample& sample, TimeNs t_ns) {
  const double mired = 1e6 / std::clamp(sample.temperature_k, 1500.0, 15000.0);
  if (!has_) {
    has_ = true;
    luminance_ = sample.luminance;
    temperature_k_ = 1e6 / mired;
  } else {
    // Smoothed per second, not per frame, so the display rate does not change it; the
    // temperature in mireds, where equal steps look equal.
    const double dt = std::max(0.0, static_cast<double>(t_ns - last_ns_) * 1e-9);
    const double a = options_.time_constant_s > 0 ? 1.0 - std::exp(-dt / options_.time_constant_s) : 1.0;
    luminance_ += a * (sample.luminance - luminance_);
    temperature_k_ = 1e6 / (1e6 / temperature_k_ + a * (mired - 1e6 / temperature_k_));
  }
  last_ns_ = t_ns;
}

double LightEstimator::scale() const {
  return std::clamp(luminance_ / options_.reference_luminance, options_.min_scale, options_.max_scale);
}

Lighting LightEstimator::apply(const Lighting& base) const {
  if (!has_) return base;
  return fixed_light(base, scale(), temperature_k_, options_.reference_temperature_k);
}

Lighting fixed_light(const Lighting& base, double scale, double temperature_k, double reference_temperature_k) {
  // The tint: the light's colour relative to the reference white, at luminance 1.
  const Vec3 tint = planckian_rgb(temperature_k).cwiseQuotient(planckian_rgb(reference_temperature_k));
  const double y = (rgb_to_xyz() * tint).y();
  const Vec3 colour = scale * tint / (y > 0 ? y : 1.0);
  Lighting l = base;
  l.ambient = base.ambient.cwiseProduct(colour);
  l.light = base.light.cwiseProduct(colour);
  return l;
}

}  // namespace arkiosk::render
