#include "arkiosk/hil_camera/camera_server.hpp"

#include <chrono>
#include <exception>
#include <future>

#include "arkiosk/camera/shared_frames.hpp"
#include "arkiosk/render/gl_context.hpp"

namespace arkiosk::hil {

namespace {

// The scene camera with the GL context it renders in: both made, used and destroyed on
// the server's thread, where the context is current.
class SceneSource final : public camera::FrameSource {
 public:
  SceneSource(std::unique_ptr<render::HeadlessGl> gl, std::unique_ptr<EmulatedCamera> camera)
      : gl_(std::move(gl)), camera_(std::move(camera)) {}
  ~SceneSource() override { camera_.reset(); }  // before its context goes
  Result<camera::CapturedFrame> next(TimeNs timeout_ns) override { return camera_->next(timeout_ns); }
  ImageSize size() const override { return camera_->size(); }
  std::string describe() const override { return camera_->describe(); }
  camera::SourceStatus status() const override { return camera_->status(); }

 private:
  std::unique_ptr<render::HeadlessGl> gl_;
  std::unique_ptr<EmulatedCamera> camera_;
};

}  // namespace

Result<std::unique_ptr<CameraServer>> CameraServer::start(const render::Scene& scene, RigPath path,
                                                          const CameraServerOptions& options) {
  return serve(
      [scene, path = std::move(path), rate_hz = options.rate_hz]() mutable
      -> Result<std::unique_ptr<camera::FrameSource>> {
        auto gl = render::HeadlessGl::create();
        if (!gl) return tl::unexpected(gl.error());
        auto camera = EmulatedCamera::create(scene, rate_hz);
        if (!camera) return tl::unexpected(camera.error());
        if (path) (*camera)->follow(std::move(path));
        return std::make_unique<SceneSource>(std::move(*gl), std::move(*camera));
      },
      options);
}

Result<std::unique_ptr<CameraServer>> CameraServer::serve(FrameSourceFactory make_source,
                                                          const CameraServerOptions& options) {
  std::unique_ptr<CameraServer> server(new CameraServer);
  std::promise<Status> started;
  auto started_result = started.get_future();
  CameraServer* self = server.get();
  server->thread_ = std::thread([self, make_source = std::move(make_source), options,
                                 started = std::move(started)]() mutable {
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
      auto source = make_source();
      if (!source) return report(source.error());
      auto writer = camera::SharedFrameWriter::create(options.name, (*source)->size(), PixelFormat::rgb24);
      if (!writer) return report(writer.error());
      while (!self->stop_.load()) {
        auto frame = (*source)->next(100'000'000);
        if (!frame && frame.error().code == Errc::timeout) continue;
        if (monotonic_ns() < self->stall_until_ns_.load()) continue;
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
