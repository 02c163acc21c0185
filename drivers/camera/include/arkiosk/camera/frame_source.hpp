#pragma once
// Where camera frames come from, behind one interface: libcamera on the box, a file (an
// image sequence or a video) for replays, a shared-memory channel written by another
// process (shared_frames.hpp), and in hil/ an emulated camera that renders a known world.
// A frame is timestamped once, on CLOCK_MONOTONIC, when it is captured.
//
// Frames point into the source's own buffers; no pixel is copied on the way to the
// renderer. A CapturedFrame keeps its buffer alive: when the last copy of it is dropped,
// the buffer goes back to the source (libcamera: its request is queued again). A source
// has a fixed number of buffers, so a consumer that holds every frame stalls it.
#include <cstdint>
#include <memory>
#include <string>

#include "arkiosk/core/error.hpp"
#include "arkiosk/core/time.hpp"
#include "arkiosk/core/video_frame.hpp"

namespace arkiosk::camera {

struct CapturedFrame {
  VideoFrame image;         // a view into `buffer`
  TimeNs t_ns = 0;          // CLOCK_MONOTONIC: the sensor's start of exposure where known
  std::uint64_t sequence = 0;
  std::shared_ptr<const void> buffer;  // the frame's pixels; released back to the source
};

struct SourceStatus {
  std::uint64_t frames = 0;    // delivered
  std::uint64_t restarts = 0;  // after a stall (no frame within the timeout)
  std::uint64_t skipped = 0;   // frames the source had but never delivered (not the newest)
  std::uint64_t retried = 0;   // copies thrown away because the frame changed under them (shm)
  std::uint64_t damaged = 0;   // frames that came broken and were dropped (a webcam's corrupt JPEG)
  std::string state;           // "running", "stalled, restarted", "ended", ...
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;

  // Waits up to `timeout_ns` for the next frame. Errc::timeout when none came (the
  // source may restart itself and say so in status()); Errc::not_found at the end of a
  // file played once.
  virtual Result<CapturedFrame> next(TimeNs timeout_ns) = 0;

  virtual ImageSize size() const = 0;
  virtual std::string describe() const = 0;  // "file frames/%04d.png at 30 Hz, looped", ...
  virtual SourceStatus status() const = 0;
};

// --- file: an image sequence or a video (OpenCV) -------------------------------------

struct FileOptions {
  // A video (.mp4, .mkv, .avi, ...), one image, a printf pattern with one %d
  // ("frames/f-%04d.png", numbered from 0 or 1), or a directory of .png/.jpg files
  // (played in name order).
  std::string path;
  bool loop = true;
  double rate_hz = 30.0;  // frames are paced at this rate; 0 delivers as fast as asked
};

Result<std::unique_ptr<FrameSource>> open_file(const FileOptions& options);

}  // namespace arkiosk::camera
