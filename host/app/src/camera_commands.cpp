#include "arkiosk/app/camera_commands.hpp"

#include <cstdlib>
#include <iostream>
#include <memory>
#include <optional>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "arkiosk/runtime/runtime.hpp"
#include "arkiosk/camera/frame_source.hpp"
#include "arkiosk/camera/libcamera_source.hpp"
#include "arkiosk/camera/shared_frames.hpp"
#include "arkiosk/core/log.hpp"
#include "arkiosk/core/test_hooks.hpp"

namespace arkiosk::app {
namespace {

auto log() { return logger("camera"); }

int failed(const Error& e) {
  log()->error("{}", e.message);
  return 1;
}

// libcamera logs INFO and WARN to stderr on its own (a missing IPA on a PC, for one);
// the appliance shows only its errors unless LIBCAMERA_LOG_LEVELS says otherwise.
void quiet_libcamera() { ::setenv("LIBCAMERA_LOG_LEVELS", "*:ERROR", 0); }

int camera_list() {
  quiet_libcamera();
  auto cameras = camera::list_cameras();
  if (!cameras) return failed(cameras.error());
  nlohmann::json list = nlohmann::json::array();
  for (const auto& c : *cameras) list.push_back({{"id", c.id}, {"model", c.model}, {"location", c.location}});
  std::cout << list.dump(2) << "\n";
  if (cameras->empty()) log()->info("no camera is attached: libcamera found none");
  else log()->info("{} camera(s)", cameras->size());
  return 0;
}

struct GrabRequest {
  std::string source, out;  // source: "libcamera[:ID]", "file:PATH", "shm:NAME" or "emulated"; empty: camera.* settings
  int skip = 0;
};

// The frame as 8-bit BGR for a PNG, whatever its layout.
cv::Mat to_bgr(const VideoFrame& f) {
  const int w = f.size.width, h = f.size.height;
  cv::Mat bgr;
  if (f.format == PixelFormat::rgb24) {
    cv::cvtColor(cv::Mat(h, w, CV_8UC3, const_cast<std::uint8_t*>(f.planes[0].data),
                         static_cast<std::size_t>(f.planes[0].stride)),
                 bgr, cv::COLOR_RGB2BGR);
    return bgr;
  }
  if (f.format == PixelFormat::yuyv) {
    cv::cvtColor(cv::Mat(h, w, CV_8UC2, const_cast<std::uint8_t*>(f.planes[0].data),
                         static_cast<std::size_t>(f.planes[0].stride)),
                 bgr, cv::COLOR_YUV2BGR_YUY2);
    return bgr;
  }
  // YUV 4:2:0: the planes packed one after another, as cvtColor wants them.
  cv::Mat packed(h * 3 / 2, w, CV_8UC1);
  std::uint8_t* out = packed.data;
  for (int p = 0; p < plane_count(f.format); ++p) {
    const ImageSize ps = plane_size(f.format, f.size, p);
    const int row = ps.width * bytes_per_pixel(f.format, p);
    for (int r = 0; r < ps.height; ++r, out += row) std::copy_n(f.planes[p].data + r * f.planes[p].stride, row, out);
  }
  cv::cvtColor(packed, bgr, f.format == PixelFormat::nv12 ? cv::COLOR_YUV2BGR_NV12 : cv::COLOR_YUV2BGR_I420);
  return bgr;
}

int camera_grab(const GrabRequest& r, const Settings& s) {
  auto source = open_camera_source(r.source, s);
  if (!source) return failed(source.error());
  Result<camera::CapturedFrame> frame = fail(Errc::timeout, "");
  for (int i = 0; i <= r.skip; ++i) {
    frame = (*source)->next(2'000'000'000);
    if (!frame) return failed(frame.error());
  }
  if (frame->image.is_dmabuf() && frame->image.planes[0].data == nullptr) {
    return failed({Errc::device, "the frame is only in a dmabuf: it cannot be written without mapping it"});
  }
  if (!cv::imwrite(r.out, to_bgr(frame->image))) return failed({Errc::io, r.out + ": cannot write the image"});
  nlohmann::json j = {{"source", (*source)->describe()},
                      {"width", frame->image.size.width},
                      {"height", frame->image.size.height},
                      {"format", format_name(frame->image.format)},
                      {"sequence", frame->sequence},
                      {"t_ns", frame->t_ns},
                      {"out", r.out}};
  std::cout << j.dump(2) << "\n";
  log()->info("frame {} from {}: {}", frame->sequence, (*source)->describe(), r.out);
  return 0;
}

}  // namespace

void add_camera_commands(CLI::App& camera, const std::function<void(CLI::App*, Action)>& set_action) {
  set_action(camera.add_subcommand("list", "list the cameras libcamera finds (JSON)"),
             [](const Settings&) { return camera_list(); });
  auto grab = std::make_shared<GrabRequest>();
  auto* g = camera.add_subcommand("grab", "write one frame of a camera source as a PNG");
  g->add_option("--source", grab->source,
                "libcamera, libcamera:ID, file:PATH (a video, an image, a %d pattern or a folder), "
                "shm:NAME (a shared-memory camera such as /arkiosk-cam-1234), or emulated (the shared camera "
                "arkiosk-emulate --camera starts; not in a box build); default: camera.source");
  g->add_option("--skip", grab->skip, "frames to drop first (let exposure settle)")->check(CLI::Range(0, 1000));
  g->add_option("--out", grab->out, "the PNG to write")->required();
  set_action(g, [grab](const Settings& s) { return camera_grab(*grab, s); });
}

}  // namespace arkiosk::app
