// Fuzz target: the calibration verbs' input parsers (points with pixels, points, pixels,
// poses, intrinsics JSON) over arbitrary bytes.
// Properties: never crashes or throws; whatever is accepted is finite (poses: rotations
// orthonormal; intrinsics: positive focal lengths and size); a rejection names the input.
#include <cmath>
#include <cstdint>
#include <string_view>

#include "fuzz_require.hpp"

#include "arkiosk/calib/input_files.hpp"

namespace {

template <class R>
void require_named(const R& r) {
  if (!r) fuzz_require(r.error().message.rfind("fuzz.txt", 0) == 0, "error names the input");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace arkiosk;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const auto point_pixels = calib::parse_point_pixels(text, "fuzz.txt", 1e-3);
  require_named(point_pixels);
  if (point_pixels)
    for (const auto& p : *point_pixels) fuzz_require(p.point.allFinite() && p.pixel.allFinite(), "finite points");
  const auto points = calib::parse_points(text, "fuzz.txt");
  require_named(points);
  if (points)
    for (const auto& p : *points) fuzz_require(p.allFinite(), "finite points");
  require_named(calib::parse_pixels(text, "fuzz.txt"));
  const auto poses = calib::parse_poses(text, "fuzz.txt", 1e-3);
  require_named(poses);
  if (poses)
    for (const auto& T : *poses)
      fuzz_require(T.matrix().allFinite() && is_rotation(T.linear(), 1e-9), "poses are rigid");
  const auto k = calib::parse_intrinsics(text, "fuzz.txt");
  require_named(k);
  if (k) fuzz_require(k->intrinsics.fx > 0 && k->intrinsics.fy > 0 && k->size.width > 0, "intrinsics valid");
  return 0;
}
