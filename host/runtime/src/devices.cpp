// The devices, opened from the configuration (runtime/runtime.hpp).
#include "arkiosk/runtime/runtime.hpp"

#include <cstdlib>

#include "arkiosk/camera/shared_frames.hpp"
#include "arkiosk/core/test_hooks.hpp"

namespace arkiosk::runtime {
namespace {

// libcamera logs INFO and WARN to stderr on its own (a missing IPA on a PC, for one);
// the appliance shows only its errors unless LIBCAMERA_LOG_LEVELS says otherwise.
void quiet_libcamera() { ::setenv("LIBCAMERA_LOG_LEVELS", "*:ERROR", 0); }

std::string pick(const std::string& asked, const std::string& configured) {
  return asked.empty() ? configured : asked;
}

}  // namespace

Result<std::unique_ptr<camera::FrameSource>> open_camera_source(const std::string& name, const Settings& s,
                                                               const display::Display* screen) {
  // A named source is KIND or KIND:ARGUMENT, KIND one of camera.source's names.
  const std::string chosen = name.empty() ? std::string(name_of(s.camera_source)) : name;
  const std::size_t colon = chosen.find(':');
  const std::optional<std::string> argument =
      colon == std::string::npos ? std::nullopt : std::optional<std::string>(chosen.substr(colon + 1));
  const auto kind = enum_named<CameraSource>(chosen.substr(0, colon));
  if (!kind || (argument && *kind == CameraSource::emulated)) {
    return fail(Errc::invalid_argument,
                "camera source '" + chosen +
                    "': give libcamera, libcamera:ID, file (camera.file), file:PATH, shm (camera.shm), shm:NAME "
                    "or emulated");
  }
  switch (*kind) {
    case CameraSource::file: return camera::open_file({argument.value_or(s.camera_file), s.camera_loop, s.camera_fps});
    case CameraSource::shm:
      if (!argument && s.camera_shm.empty()) {
        return fail(Errc::invalid_argument, "camera source 'shm': camera.shm is empty; give the shared camera's name, "
                                            "such as /arkiosk-cam-1234, or --source shm:NAME");
      }
      return camera::open_shared({argument.value_or(s.camera_shm)});
    case CameraSource::emulated:
      if constexpr (kTestHooks) {
        // The emulator names its shared camera to the child it starts; arkiosk links no hil code.
        const char* emulated = std::getenv(camera::kEmulatedCameraEnv);
        if (emulated == nullptr || *emulated == '\0') {
          return fail(Errc::not_found, std::string("camera source 'emulated': ") + camera::kEmulatedCameraEnv +
                                           " is not set; run arkiosk under `arkiosk-emulate --camera SCENE`, "
                                           "or give --source shm:NAME");
        }
        return camera::open_shared({emulated});
      } else {
        return fail(Errc::not_found, "camera source 'emulated': this arkiosk is a box build, without the emulated "
                                     "devices; give libcamera[:ID], file:PATH or shm:NAME");
      }
    case CameraSource::libcamera: break;
  }
  quiet_libcamera();
  camera::LibcameraOptions o;
  o.camera = argument.value_or(s.camera_id);
  o.size = {s.camera_width, s.camera_height};
  o.format = std::string(name_of(s.camera_format));
  o.fps = s.camera_fps;
  if (s.camera_buffers == CameraBuffers::display && screen != nullptr) {
    std::string why_not;
    o.allocate = screen->buffer_allocator(&why_not);
    if (!o.allocate) {
      return fail(Errc::invalid_argument, "camera.buffers = \"display\": " + why_not +
                                              "; set camera.buffers = \"camera\" for the camera's own memory");
    }
  }
  return camera::open_libcamera(o);
}

nlohmann::json video_path_json(const render::VideoPathStats& path) {
  return {{"imported", path.imported}, {"uploaded", path.uploaded}, {"refused", path.refused}, {"refusal", path.refusal}};
}

Result<OpenedDisplay> open_display(const DisplayChoice& c, ImageSize size, const Settings& s) {
  // A window or KMS output makes its own GL context current; files use a headless one.
  OpenedDisplay opened;
  Result<std::unique_ptr<display::Display>> out = fail(Errc::invalid_argument, "");
  switch (c.backend.value_or(s.display_backend)) {
    case DisplayBackend::headless: {
      auto gl = render::HeadlessGl::create();
      if (!gl) return tl::unexpected(gl.error());
      opened.headless = std::move(*gl);
      out = display::open_headless({size, pick(c.frames_pattern, s.display_frames), pick(c.video, s.display_video),
                                    s.display_fps});
      break;
    }
    case DisplayBackend::window: {
      display::WindowOptions w;
      w.size = size;
      out = display::open_window(w);
      break;
    }
    case DisplayBackend::kms:
      out = display::open_kms({pick(c.device, s.display_device), pick(c.connector, s.display_connector),
                               pick(c.mode, s.display_mode), 1000});
      break;
  }
  if (!out) return tl::unexpected(out.error());
  opened.display = std::move(*out);
  return opened;
}

Result<std::unique_ptr<gpio::GpioButtons>> open_buttons(const Settings& s, gpio::GpioButtons::Listener on_event) {
  return gpio::GpioButtons::open(buttons_config(s), std::move(on_event));
}

std::unique_ptr<tracker::TrackerStream> open_tracker(tracker::TrackerStream::Listener on_report) {
  return std::make_unique<tracker::TrackerStream>(tracker::StreamOptions{}, std::move(on_report));
}

}  // namespace arkiosk::runtime
