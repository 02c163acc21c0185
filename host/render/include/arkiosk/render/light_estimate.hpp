#pragma once
// The room's light, estimated from the camera image (as ARCore and ARKit do) so that
// virtual objects are as bright, and as warm or cold, as the real ones around them:
// the mean linear colour of each frame outside the pixels the virtual objects cover, its
// luminance and correlated colour temperature, smoothed over time, applied to
// Frame::lighting (compositor.hpp).
#include <cstdint>
#include <optional>
#include <span>

#include "arkiosk/core/error.hpp"
#include "arkiosk/core/time.hpp"
#include "arkiosk/core/transform.hpp"
#include "arkiosk/core/video_frame.hpp"

namespace arkiosk::render {

struct Lighting;

// A rectangle of image pixels, row 0 at the top, [x, x + width) x [y, y + height).
struct ImageRect {
  int x = 0, y = 0, width = 0, height = 0;
  bool contains(int px, int py) const { return px >= x && px < x + width && py >= y && py < y + height; }
};

struct LightSample {
  Vec3 linear_rgb = Vec3::Zero();  // mean linear sRGB of the pixels measured
  double luminance = 0.0;          // its relative luminance (Y), 0 to 1
  double temperature_k = 0.0;      // its correlated colour temperature (McCamy), 1500 to 15000 K
  std::size_t pixels = 0;          // how many pixels were measured
};

// Measures every `step`-th pixel of every `step`-th row outside `exclude`, decoding sRGB
// (and YUV with the frame's matrix and range). Fails on a frame whose planes are not
// mapped (a dmabuf-only frame) or when every pixel is excluded.
Result<LightSample> measure_light(const VideoFrame& frame, std::span<const ImageRect> exclude, int step = 8);

// McCamy's cubic from the CIE 1931 chromaticity of linear sRGB (D65 white: 6504 K).
double colour_temperature(const Vec3& linear_rgb);
// The linear sRGB of a Planckian light at `kelvin` (Kim et al.'s fit of the locus,
// 1667 to 25000 K), scaled to luminance 1.
Vec3 planckian_rgb(double kelvin);

struct LightEstimateOptions {
  double time_constant_s = 0.5;       // exponential smoothing: 63 % of a step after this long
  double reference_luminance = 0.18;  // a frame this bright leaves the light as configured
  double min_scale = 0.1, max_scale = 3.0;
  double reference_temperature_k = 6504.0;  // a frame this white leaves its colour alone
};

// Smooths the samples over time and turns them into Lighting: the ambient and the
// directional light scaled by luminance / reference and tinted by the temperature.
class LightEstimator {
 public:
  explicit LightEstimator(LightEstimateOptions options = {}) : options_(options) {}
  void add(const LightSample& sample, TimeNs t_ns);
  bool has_estimate() const { return has_; }
  double scale() const;                 // the smoothed luminance over the reference, clamped
  double temperature_k() const { return temperature_k_; }
  // `base` with the estimate applied (unchanged before the first sample).
  Lighting apply(const Lighting& base) const;

 private:
  LightEstimateOptions options_;
  bool has_ = false;
  TimeNs last_ns_ = 0;
  double luminance_ = 0.0, temperature_k_ = 6504.0;
};

// A fixed light by configuration: `scale` times the base, at `temperature_k`.
Lighting fixed_light(const Lighting& base, double scale, double temperature_k, double reference_temperature_k = 6504.0);

}  // namespace arkiosk::render
