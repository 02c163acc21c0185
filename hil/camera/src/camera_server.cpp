#include "arkiosk/hil_camera/camera_server.hpp"

#include <chrono>
#include <exception>
#include <future>

#include "arkiosk/camera/shared_frames.hpp"
#include "arkiosk/render/gl_context.hpp"

namespace arkiosk::hil {

Result<std::unique_ptr<CameraServer>> CameraServer::start(const render::Scene& scene, CameraPath path,
                                                          const CameraServerOptions& options) {
  std::unique_ptr<CameraServer> server(new CameraServer);
  std::promise<Status> started;
  auto started_result = started.get_future();
  CameraServer* self = server.get();
  server->thread_ = std::thread([self, scene, path = std::move(path), options, started = std::move(started)]() mutable {
    bool first = true;
    const auto report = [&](const Error& e) {
      if (first) {
        first = false;
        started.set_value(tl::unexpected(e));
        return;
      }
      const std::lock_guard lock(self->mutex_);
      if (self->error_.empty()) self->error_ = e.message;
    };
    try {
      // Everything GL lives on this thread: the context is current here only.
      auto gl = render::HeadlessGl::create();
      if (!gl) return report(gl.error());
      auto camera = EmulatedCamera::create(scene, options.rate_hz);
      if (!camera) return report(camera.error());
      if (path) (*camera)->follow(std::move(path));
      auto writer = camera::SharedFrameWriter::create(options.name, scene.size, PixelFormat::rgb24);
      if (!writer) return report(writer.error());
      while (!self->stop_.load()) {
        auto frame = (*camera)->next(100'000'000);
        if (!frame && frame.error().code == Errc::timeout) continue;
        const Status published = frame ? writer->publish(frame->image, frame->t_ns) : Status(tl::unexpected(frame.error()));
        if (!published) {
          if (first) return report(published.error());
          report(published.error());
          std::this_thread::sleep_for(std::chrono::milliseconds(100));  // a failing frame does not spin
          continue;
        }
        if (first) {
          first = false;
          started.set_value(Status{});
        }
        self->frames_.fetch_add(1);
      }
    } catch (const std::exception& e) {  // nothing may escape a thread
      report({Errc::io, std::string("stopped: ") + e.what()});
    }
    if (first) report({Errc::io, "stopped before its first frame"});
  });
  if (auto ok = started_result.get(); !ok) {
    server->thread_.join();
    return fail(ok.error().code, "emulated camera: " + ok.error().message);
  }
  return server;
}

CameraServer::~CameraServer() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
}

std::string CameraServer::error() const {
  const std::lock_guard lock(mutex_);
  return error_;
}

}  // namespace arkiosk::hil
