#include <cstdint>

#include "arkiosk/display/display.hpp"

namespace arkiosk::display {

Rect fit_rect(ImageSize src, ImageSize dst) {
  if (src.width <= 0 || src.height <= 0 || dst.width <= 0 || dst.height <= 0) return {};
  // Integer maths, rounded to nearest, so equal aspects fill dst exactly.
  const std::int64_t sw = src.width, sh = src.height, dw = dst.width, dh = dst.height;
  std::int64_t w = dw, h = dh;
  if (dw * sh <= dh * sw) h = (2 * dw * sh + sw) / (2 * sw);  // width-limited: bars above and below
  else w = (2 * dh * sw + sh) / (2 * sh);                     // height-limited: bars left and right
  w = w < 1 ? 1 : w;
  h = h < 1 ? 1 : h;
  return Rect{static_cast<int>((dw - w) / 2), static_cast<int>((dh - h) / 2), static_cast<int>(w),
              static_cast<int>(h)};
}

}  // namespace arkiosk::display
