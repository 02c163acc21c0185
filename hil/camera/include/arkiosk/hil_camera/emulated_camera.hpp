#pragma once
// The emulated camera: a FrameSource that renders a scene's real world, which we built
// and know exactly, through the real compositor, just as the paper tested its depth-based
// methods on artificially generated depth maps. With each colour frame it gives the
// ground truth: the camera-space depth map and which real object each pixel shows.
//
// It draws with the GL context current on the calling thread (render::HeadlessGl in
// tests and the demo) and must be called from that thread.
#include <memory>
#include <vector>

#include "arkiosk/camera/frame_source.hpp"
#include "arkiosk/core/depth.hpp"
#include "arkiosk/render/scene.hpp"

namespace arkiosk::hil {

struct GroundTruth {
  DepthMap depth;                   // camera Z in metres; 0 where no real object is
  std::vector<std::uint8_t> object;  // per pixel: 1 + the index in scene.real, 0 for none
};

class EmulatedCamera final : public camera::FrameSource {
 public:
  // rate_hz paces frames as a real camera would (0: as fast as asked).
  static Result<std::unique_ptr<EmulatedCamera>> create(const render::Scene& scene, double rate_hz);
  ~EmulatedCamera() override;

  // The camera's pose for the next frames (it can follow the tracker's camera receiver).
  void set_pose(const Transform& T_world_camera);

  Result<camera::CapturedFrame> next(TimeNs timeout_ns) override;
  ImageSize size() const override;
  std::string describe() const override;
  camera::SourceStatus status() const override;

  // The truth of the frame `next()` returned last.
  const GroundTruth& truth() const;

  struct State;  // in the source file

 private:
  EmulatedCamera() = default;
  std::unique_ptr<State> state_;
};

}  // namespace arkiosk::hil
