#pragma once
// Where depth-based occlusion and collision get the real world's depth: one interface
// over the paper's sources. Each gives a camera-space depth map (core/depth.hpp: Z in
// metres, 0 or NaN no data) in the frame and on the pixels of the camera the compositor
// draws with:
//   FileDepthSource     a depth-map file (depth_map_io.hpp), read once
//   StereoDepthSource   an unrectified grey pair of a calibrated rig (stereo_rig.hpp)
//   render::ModelDepthSource   the registered models drawn depth-only (paper, 4.2)
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "arkiosk/core/depth.hpp"
#include "arkiosk/core/error.hpp"
#include "arkiosk/core/time.hpp"
#include "arkiosk/core/transform.hpp"
#include "arkiosk/world/stereo_depth.hpp"
#include "arkiosk/world/stereo_rig.hpp"

namespace arkiosk::world {

// What a frame's depth is asked with; each source reads what it needs.
struct DepthQuery {
  TimeNs t_ns = 0;                                   // the camera frame's time
  Transform T_world_camera = Transform::Identity();  // where the camera was (model source)
  const GreyImage* left = nullptr;                   // stereo: the rig's frames at t_ns
  const GreyImage* right = nullptr;
};

class DepthSource {
 public:
  virtual ~DepthSource() = default;
  virtual Result<DepthMap> depth(const DepthQuery& query) = 0;
  virtual std::string describe() const = 0;  // for logs and errors: what it reads
};

// A fixed depth map from a file: the same map for every query. It holds for the camera
// pose it was captured from. Read at creation, so no file I/O happens per frame.
class FileDepthSource final : public DepthSource {
 public:
  // Fails when the file cannot be read or parsed, or (given `expected`) its size differs.
  static Result<std::unique_ptr<FileDepthSource>> open(const std::filesystem::path& path,
                                                       std::optional<ImageSize> expected = std::nullopt);
  Result<DepthMap> depth(const DepthQuery& query) override;
  std::string describe() const override;

 private:
  FileDepthSource(std::filesystem::path path, DepthMap map) : path_(std::move(path)), map_(std::move(map)) {}
  std::filesystem::path path_;
  DepthMap map_;
};

// Depth from each query's left and right grey frames, on the left camera's pixels.
class StereoDepthSource final : public DepthSource {
 public:
  // Fails on a bad rig (StereoRectifier::create) or matching options.
  static Result<std::unique_ptr<StereoDepthSource>> create(const StereoRig& rig, const StereoOptions& options,
                                                           const RectifyOptions& rectify = {});
  Result<DepthMap> depth(const DepthQuery& query) override;
  std::string describe() const override;
  const StereoRectifier& rectifier() const { return rectifier_; }

 private:
  StereoDepthSource(StereoRectifier r, const StereoOptions& o) : rectifier_(std::move(r)), options_(o) {}
  StereoRectifier rectifier_;
  StereoOptions options_;
};

}  // namespace arkiosk::world
