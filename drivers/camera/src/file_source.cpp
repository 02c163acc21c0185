// The file backend: an image sequence or a video replayed as a camera, paced at a rate.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <thread>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "arkiosk/camera/frame_source.hpp"
#include "frame_pool.hpp"

namespace arkiosk::camera {
namespace {

namespace fs = std::filesystem;

bool is_image(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" || ext == ".ppm" || ext == ".pgm";
}

// The frames of a sequence: a directory's images in name order, a %d pattern's files
// from 0 (or 1) until the first missing number, or one image.
Result<std::vector<fs::path>> sequence_files(const std::string& path) {
  std::vector<fs::path> files;
  if (fs::is_directory(path)) {
    for (const auto& e : fs::directory_iterator(path))
      if (e.is_regular_file() && is_image(e.path())) files.push_back(e.path());
    std::sort(files.begin(), files.end());
    if (files.empty()) return fail(Errc::not_found, path + ": the directory holds no .png or .jpg images");
    return files;
  }
  if (path.find('%') != std::string::npos) {
    auto name = [&](int i) {
      std::vector<char> buffer(path.size() + 32);
      std::snprintf(buffer.data(), buffer.size(), path.c_str(), i);
      return fs::path(buffer.data());
    };
    int first = fs::exists(name(0)) ? 0 : 1;
    for (int i = first; fs::exists(name(i)); ++i) files.push_back(name(i));
    if (files.empty()) return fail(Errc::not_found, path + ": no file matches the pattern (from number 0 or 1)");
    return files;
  }
  files.push_back(path);
  return files;
}

class FileSource final : public FrameSource {
 public:
  static Result<std::unique_ptr<FrameSource>> open(const FileOptions& o) {
    if (!(o.rate_hz >= 0.0) || o.rate_hz > 1000.0) {
      return fail(Errc::invalid_argument, "file source rate " + std::to_string(o.rate_hz) + " Hz: allowed 0 to 1000");
    }
    auto s = std::unique_ptr<FileSource>(new FileSource(o));
    const bool video = !fs::is_directory(o.path) && o.path.find('%') == std::string::npos && !is_image(o.path);
    if (video) {
      if (!fs::exists(o.path)) return fail(Errc::not_found, o.path + ": no such file");
      if (!s->video_.open(o.path, cv::CAP_FFMPEG)) {
        return fail(Errc::parse, o.path + ": OpenCV cannot open it as a video");
      }
    } else {
      auto files = sequence_files(o.path);
      if (!files) return tl::unexpected(files.error());
      s->files_ = std::move(*files);
    }
    // The first frame fixes the size, and shows now that the file can be read at all.
    cv::Mat first;
    if (auto ok = s->decode(first); !ok) return tl::unexpected(ok.error());
    s->size_ = {first.cols, first.rows};
    s->pending_ = first;
    s->pool_ = std::make_unique<detail::FramePool>(4, static_cast<std::size_t>(3 * first.cols * first.rows));
    s->status_.state = "running";
    s->start_ns_ = monotonic_ns();
    return std::unique_ptr<FrameSource>(std::move(s));
  }

  Result<CapturedFrame> next(TimeNs timeout_ns) override {
    if (ended_) return fail(Errc::not_found, describe() + ": the end (played once)");
    // Pacing: frame i is due at start + i / rate.
    const TimeNs now = monotonic_ns();
    if (options_.rate_hz > 0) {
      const TimeNs due = start_ns_ + s_to_ns(static_cast<double>(index_) / options_.rate_hz);
      if (due - now > timeout_ns) {
        std::this_thread::sleep_for(std::chrono::nanoseconds(timeout_ns));
        return fail(Errc::timeout, describe() + ": the next frame is not due yet");
      }
      if (due > now) std::this_thread::sleep_for(std::chrono::nanoseconds(due - now));
    }
    // A buffer first: with none free, no frame is read (and none lost).
    auto buffer = pool_->acquire();
    if (!buffer) {
      return fail(Errc::timeout, describe() + ": every frame buffer is still held by its consumers");
    }
    cv::Mat bgr;
    if (!pending_.empty()) {
      bgr = pending_;
      pending_.release();
    } else if (auto ok = decode(bgr); !ok) {
      return tl::unexpected(ok.error());
    }
    if (bgr.empty()) {  // the end
      if (!options_.loop) {
        ended_ = true;
        status_.state = "ended";
        return fail(Errc::not_found, describe() + ": the end (played once)");
      }
      position_ = 0;
      if (video_.isOpened()) video_.set(cv::CAP_PROP_POS_FRAMES, 0);
      if (auto ok = decode(bgr); !ok) return tl::unexpected(ok.error());
      if (bgr.empty()) return fail(Errc::parse, options_.path + ": holds no frame after rewinding");
    }
    if (bgr.cols != size_.width || bgr.rows != size_.height) {
      return fail(Errc::invalid_argument, options_.path + ": frame " + std::to_string(position_) + " is " +
                                              std::to_string(bgr.cols) + "x" + std::to_string(bgr.rows) +
                                              ", not " + std::to_string(size_.width) + "x" +
                                              std::to_string(size_.height) + " as the first");
    }
    cv::Mat rgb(size_.height, size_.width, CV_8UC3, buffer->data());
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
    CapturedFrame f;
    f.image.format = PixelFormat::rgb24;
    f.image.size = size_;
    f.image.planes[0] = {buffer->data(), 3 * size_.width};
    f.t_ns = monotonic_ns();
    f.sequence = index_++;
    f.buffer = std::move(buffer);
    ++status_.frames;
    return f;
  }

  ImageSize size() const override { return size_; }
  std::string describe() const override {
    char rate[32];
    std::snprintf(rate, sizeof rate, "%g Hz", options_.rate_hz);
    return "file " + options_.path + " at " + (options_.rate_hz > 0 ? std::string(rate) : "full speed") +
           (options_.loop ? ", looped" : ", once");
  }
  SourceStatus status() const override { return status_; }

 private:
  explicit FileSource(FileOptions o) : options_(std::move(o)) {}

  // The next frame as BGR; empty at the end.
  Status decode(cv::Mat& bgr) {
    if (video_.isOpened()) {
      if (!video_.read(bgr)) bgr.release();
      ++position_;
      return {};
    }
    if (position_ >= files_.size()) {
      bgr.release();
      return {};
    }
    const fs::path& file = files_[position_++];
    bgr = cv::imread(file.string(), cv::IMREAD_COLOR);
    if (bgr.empty()) return fail(Errc::parse, file.string() + ": cannot read it as an image");
    return {};
  }

  FileOptions options_;
  cv::VideoCapture video_;
  std::vector<fs::path> files_;
  std::size_t position_ = 0;  // next file, or frames read from the video
  cv::Mat pending_;
  ImageSize size_;
  std::unique_ptr<detail::FramePool> pool_;
  std::uint64_t index_ = 0;
  TimeNs start_ns_ = 0;
  bool ended_ = false;
  SourceStatus status_;
};

}  // namespace

Result<std::unique_ptr<FrameSource>> open_file(const FileOptions& options) { return FileSource::open(options); }

}  // namespace arkiosk::camera
