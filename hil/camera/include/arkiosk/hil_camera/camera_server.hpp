#pragma once
// The emulated camera served to another process: a thread renders the scene's real world
// (EmulatedCamera, its own headless GL context) along a camera path and publishes each
// frame into a shared-memory channel (camera/shared_frames.hpp). `arkiosk-emulate
// --camera SCENE` runs one, so the real `arkiosk` reads it as `--source emulated`,
// knowing nothing of hil/.
#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "arkiosk/core/time.hpp"
#include "arkiosk/hil_camera/emulated_camera.hpp"

namespace arkiosk::hil {

struct CameraServerOptions {
  std::string name;       // the shm object, "/arkiosk-cam-<pid>"
  double rate_hz = 30.0;  // frames per second, paced as a camera would be
};

// Makes the frame source on the server's thread, where a GL context it needs must live.
using FrameSourceFactory = std::function<Result<std::unique_ptr<camera::FrameSource>>()>;

class CameraServer {
 public:
  // Returns once the first frame is published, or with the error that stopped it (no GL,
  // a bad scene, a name in use).
  static Result<std::unique_ptr<CameraServer>> start(const render::Scene& scene, RigPath path,
                                                     const CameraServerOptions& options);
  // Any other source (the target camera of the camera-calibration flow), paced by itself.
  static Result<std::unique_ptr<CameraServer>> serve(FrameSourceFactory make_source,
                                                     const CameraServerOptions& options);
  ~CameraServer();  // stops the thread; readers then see the writer gone
  CameraServer(const CameraServer&) = delete;
  CameraServer& operator=(const CameraServer&) = delete;

  std::uint64_t frames() const { return frames_.load(); }
  // A stalled camera (a fault test's): no frame is published until this CLOCK_MONOTONIC
  // time; the source keeps its pace, and the frames it renders meanwhile are dropped.
  void stall_until(TimeNs t_ns) { stall_until_ns_.store(t_ns); }
  // The first error after start (a frame that failed to render), or "".
  std::string error() const;

 private:
  CameraServer() = default;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> frames_{0};
  std::atomic<TimeNs> stall_until_ns_{0};
  mutable std::mutex mutex_;
  std::string error_;
  std::thread thread_;
};

}  // namespace arkiosk::hil
