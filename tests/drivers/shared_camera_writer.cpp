// A stand-in for the emulator's camera in the CLI tests: writes a known picture into a
// shared camera until SIGTERM (a clean close) or SIGKILL (a writer that dies).
// RGB24 pixel (x, y) is (8x mod 256, 8y mod 256, 200); NV12 is a luma ramp on grey.
// usage: shared_camera_writer NAME rgb24|nv12 WIDTHxHEIGHT RATE_HZ
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "arkiosk/camera/shared_frames.hpp"

namespace {
volatile std::sig_atomic_t stop = 0;
void on_signal(int) { stop = 1; }
}  // namespace

int main(int argc, char** argv) {
  using namespace arkiosk;
  int w = 0, h = 0;
  if (argc != 5 || std::sscanf(argv[3], "%dx%d", &w, &h) != 2) {
    std::fprintf(stderr, "usage: %s NAME rgb24|nv12 WIDTHxHEIGHT RATE_HZ\n", argv[0]);
    return 2;
  }
  const bool rgb = std::strcmp(argv[2], "rgb24") == 0;
  const double rate = std::stod(argv[4]);
  std::signal(SIGTERM, on_signal);
  std::signal(SIGINT, on_signal);
  auto writer = camera::SharedFrameWriter::create(argv[1], {w, h}, rgb ? PixelFormat::rgb24 : PixelFormat::nv12, 3);
  if (!writer) {
    std::fprintf(stderr, "%s\n", writer.error().message.c_str());
    return 1;
  }
  std::vector<std::uint8_t> pixels(static_cast<std::size_t>(rgb ? 3 * w * h : w * h * 3 / 2), 128);
  VideoFrame f;
  f.format = writer->layout().format;
  f.size = {w, h};
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if (rgb) {
        std::uint8_t* p = &pixels[static_cast<std::size_t>(3 * (y * w + x))];
        p[0] = static_cast<std::uint8_t>(8 * x);
        p[1] = static_cast<std::uint8_t>(8 * y);
        p[2] = 200;
      } else {
        pixels[static_cast<std::size_t>(y * w + x)] = static_cast<std::uint8_t>(16 + (x + y) % 200);
      }
    }
  f.planes[0] = {pixels.data(), rgb ? 3 * w : w};
  if (!rgb) f.planes[1] = {pixels.data() + w * h, w};
  std::printf("ready\n");
  std::fflush(stdout);
  while (stop == 0) {
    if (auto ok = writer->publish(f, monotonic_ns()); !ok) {
      std::fprintf(stderr, "%s\n", ok.error().message.c_str());
      return 1;
    }
    std::this_thread::sleep_for(std::chrono::duration<double>(1.0 / rate));
  }
  return 0;  // the writer closes the channel and unlinks its name
}
