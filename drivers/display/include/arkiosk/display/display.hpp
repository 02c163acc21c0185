#pragma once
// Where the compositor's frames go: a DRM/KMS output on the box (GBM + EGL + atomic
// commits with fences), a GLFW window for development, or headless files (PNG frames,
// a video). All three behind one interface; see docs/display.md.
//
// A display shows colour attachment 0 of a GL framebuffer object that lives on the
// current GLES 3 context. The window and KMS displays create that context (and make it
// current) themselves; the headless display uses the one the caller made current
// (render::HeadlessGl). Call a display from the thread that owns its context.
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "arkiosk/core/camera.hpp"
#include "arkiosk/core/error.hpp"
#include "arkiosk/core/video_frame.hpp"

namespace arkiosk::display {

// A rectangle in pixels, row 0 at the top.
struct Rect {
  int x = 0;
  int y = 0;
  int width = 0;
  int height = 0;
};

// Where a src-sized image lands in dst when scaled to fit with its aspect ratio kept,
// centred (the rest is black bars). Empty when either size is not positive.
Rect fit_rect(ImageSize src, ImageSize dst);

struct PresentStats {
  std::uint64_t frames = 0;     // successful presents
  double interval_ms_mean = 0;  // between successive presents
  double interval_ms_max = 0;
  double wait_ms_max = 0;       // longest a present blocked on the previous flip (KMS)
  std::uint64_t late = 0;       // intervals over 1.5 refresh periods: missed vblanks (KMS)
};

class Display {
 public:
  virtual ~Display() = default;

  // The output's pixels.
  virtual ImageSize size() const = 0;

  // Shows colour attachment 0 of `gl_framebuffer` (`size` pixels, GL's bottom-up rows),
  // scaled to fit the output with its aspect ratio kept, black bars around it. Leaves
  // the caller's framebuffer bindings, viewport, scissor test, colour mask and clear colour
  // as they were.
  virtual Status present(unsigned gl_framebuffer, ImageSize size) = 0;

  // The user closed the window (or pressed Esc in it).
  virtual bool close_requested() const { return false; }

  // "kms /dev/dri/card0 HDMI-A-1 1280x720@60", "window 640x480", "headless 640x480 ...".
  virtual std::string describe() const = 0;

  virtual PresentStats stats() const = 0;

  // Dmabufs in this display's own memory, for the camera to fill (camera.buffers =
  // "display"), so the renderer imports buffers of its own device: a KMS card that
  // exports PRIME buffers gives its dumb buffers. Empty where the display has none
  // to give (headless, window, a card without PRIME such as bochs-drm); `why_not` says why.
  virtual DmabufAllocator buffer_allocator(std::string* why_not = nullptr) const {
    if (why_not != nullptr) *why_not = describe() + " has no buffers of its own to give the camera";
    return {};
  }
};

// --- headless: files ------------------------------------------------------------------

struct HeadlessOptions {
  ImageSize size{640, 480};
  // PNG per frame, printf-style with one %d for the frame index from 0, e.g.
  // "out/frame-%06d.png"; "" writes none. Each is written to a temp file and renamed.
  std::string png_pattern;
  // One video of every frame: .mp4 (MPEG-4 part 2, "mp4v"), .mkv (FFV1, lossless) or
  // .avi (Motion JPEG); "" writes none.
  std::string video_path;
  double fps = 30;  // the video's frame rate
};

// Needs a current GLES 3 context. Creates missing directories.
Result<std::unique_ptr<Display>> open_headless(const HeadlessOptions& options);

// --- window: GLFW, for development ----------------------------------------------------

struct WindowOptions {
  ImageSize size{1280, 720};
  std::string title = "arkiosk";
  bool vsync = true;
  // Called by present() with the window's back buffer just before the swap (what will be
  // shown: RGBA, row 0 at the top). For tests and screenshots; costs a read-back a frame.
  std::function<void(ImageSize, std::span<const std::uint8_t>)> on_present;
};

// Opens a window with a GLES 3.0 context created through EGL and makes it current. Needs
// an X11 or Wayland display (DISPLAY / WAYLAND_DISPLAY). Fails when built without GLFW.
Result<std::unique_ptr<Display>> open_window(const WindowOptions& options);

// --- KMS: the box's video output ------------------------------------------------------

struct KmsOptions {
  // "/dev/dri/card0"; "" takes the first /dev/dri/card* on which the request can be met.
  std::string device;
  std::string connector = "auto";  // "auto" or a name such as "HDMI-A-1" (see kms_selection.hpp)
  std::string mode = "auto";       // "auto", "1280x720", "1280x720@60", "720x576i@50"
  int flip_timeout_ms = 1000;      // a flip that takes longer is an error (a hung pipe)
};

// Takes the output (the caller must be DRM master: no desktop on that card), sets the mode
// on the first present and page-flips on each one after. Makes its GLES 3 context current.
// Fails when built without KMS support.
Result<std::unique_ptr<Display>> open_kms(const KmsOptions& options);

// The backends this build has: "headless", then "window" and "kms" if built with them.
std::vector<std::string_view> backends_built();

}  // namespace arkiosk::display
