#include "arkiosk/world/depth_source.hpp"

#include <cstdio>

#include "arkiosk/world/depth_map_io.hpp"

namespace arkiosk::world {
namespace {

std::string size_text(ImageSize s) { return std::to_string(s.width) + "x" + std::to_string(s.height); }

}  // namespace

Result<std::unique_ptr<FileDepthSource>> FileDepthSource::open(const std::filesystem::path& path,
                                                               std::optional<ImageSize> expected) {
  auto map = read_depth_map(path);
  if (!map) return tl::unexpected(map.error());
  if (expected && (map->size.width != expected->width || map->size.height != expected->height)) {
    return fail(Errc::invalid_argument, path.string() + ": the depth map is " + size_text(map->size) +
                                            " but the camera's images are " + size_text(*expected));
  }
  return std::unique_ptr<FileDepthSource>(new FileDepthSource(path, std::move(*map)));
}

Result<DepthMap> FileDepthSource::depth(const DepthQuery&) { return map_; }

std::string FileDepthSource::describe() const {
  return "depth-map file " + path_.string() + " (" + size_text(map_.size) + ")";
}

Result<std::unique_ptr<StereoDepthSource>> StereoDepthSource::create(const StereoRig& rig, const StereoOptions& options,
                                                                     const RectifyOptions& rectify) {
  if (auto ok = check_stereo_options(options, rig.size); !ok) return tl::unexpected(ok.error());
  auto r = StereoRectifier::create(rig, rectify);
  if (!r) return tl::unexpected(r.error());
  return std::unique_ptr<StereoDepthSource>(new StereoDepthSource(std::move(*r), options));
}

Result<DepthMap> StereoDepthSource::depth(const DepthQuery& q) {
  if (!q.left || !q.right) {
    return fail(Errc::invalid_argument, describe() + ": the query must carry the left and right grey frames");
  }
  return rectifier_.depth(*q.left, *q.right, options_);
}

std::string StereoDepthSource::describe() const {
  char text[160];
  std::snprintf(text, sizeof text, "stereo rig %dx%d, baseline %.1f mm, disparities %d to %d", rectifier_.rig().size.width,
                rectifier_.rig().size.height, 1e3 * rectifier_.baseline_m(), options_.min_disparity,
                options_.max_disparity);
  return text;
}

}  // namespace arkiosk::world
