// The headless display: frames into files, on the caller's GL context. For tests, CI
// artefacts and recording a run on the box without a screen.
#include <EGL/egl.h>
#include <GLES3/gl3.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <optional>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "arkiosk/display/display.hpp"
#include "gl_blit.hpp"
#include "present_stats.hpp"

namespace arkiosk::display {
namespace {

namespace fs = std::filesystem;

// "out/frame-%06d.png" split around its one %d; %% is a literal percent sign.
struct FramePattern {
  std::string prefix, suffix;
  int width = 0;
  bool zero_pad = false;

  std::string format(std::uint64_t index) const {
    std::string n = std::to_string(index);
    const auto w = static_cast<std::size_t>(width);
    if (n.size() < w) n.insert(0, w - n.size(), zero_pad ? '0' : ' ');
    return prefix + n + suffix;
  }
};

Result<FramePattern> parse_pattern(const std::string& text) {
  const auto bad = [&](const std::string& why) {
    return fail(Errc::invalid_argument, "PNG pattern '" + text + "': " + why +
                                            " (e.g. out/frame-%06d.png)");
  };
  FramePattern p;
  bool seen = false;
  std::string* part = &p.prefix;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] != '%') {
      part->push_back(text[i]);
      continue;
    }
    if (i + 1 < text.size() && text[i + 1] == '%') {
      part->push_back('%');
      ++i;
      continue;
    }
    std::size_t j = i + 1;
    if (j < text.size() && text[j] == '0') {
      p.zero_pad = true;
      ++j;
    }
    while (j < text.size() && std::isdigit(static_cast<unsigned char>(text[j])) && p.width < 100)
      p.width = p.width * 10 + (text[j++] - '0');
    if (j >= text.size() || text[j] != 'd')
      return bad("only %d (with a width, e.g. %06d) may follow a '%'; write %% for a percent sign");
    if (seen) return bad("has more than one %d");
    seen = true;
    part = &p.suffix;
    i = j;
  }
  if (!seen) return bad("has no %d for the frame index");
  if (p.suffix.find('/') != std::string::npos) return bad("the %d must be in the file name, not a directory");
  return p;
}

// Creates the directory if needed and proves it takes files (root ignores modes, a
// read-only mount does not).
Status ensure_writable_dir(const fs::path& file, const std::string& what) {
  fs::path dir = file.parent_path();
  if (dir.empty()) dir = ".";
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) {
    return fail(Errc::io, "cannot create the directory " + dir.string() + " for the " + what + ": " +
                              (ec ? ec.message() : "a file is in the way"));
  }
  const fs::path probe = dir / (".arkiosk-probe-" + std::to_string(::getpid()));
  std::FILE* f = std::fopen(probe.c_str(), "wb");
  if (f == nullptr) {
    return fail(Errc::io, "the directory " + dir.string() + " for the " + what +
                              " is not writable: " + std::strerror(errno));
  }
  std::fclose(f);
  fs::remove(probe, ec);
  return {};
}

struct VideoCodec {
  const char* extension;
  const char* fourcc;
  const char* name;
};
// Encoders built into FFmpeg itself, so Debian's and the board's FFmpeg both have them.
constexpr VideoCodec kVideoCodecs[] = {
    {".mp4", "mp4v", "MPEG-4 part 2"},
    {".mkv", "FFV1", "lossless"},
    {".avi", "MJPG", "Motion JPEG"},
};

Result<VideoCodec> codec_for(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  for (const VideoCodec& c : kVideoCodecs)
    if (ext == c.extension) return c;
  return fail(Errc::invalid_argument, "video '" + path.string() + "': unknown extension '" + ext +
                                          "'; use .mp4 (mp4v), .mkv (FFV1) or .avi (MJPG)");
}

class HeadlessDisplay final : public Display {
 public:
  explicit HeadlessDisplay(const HeadlessOptions& o) : options_(o) {}

  ~HeadlessDisplay() override {
    try {
      if (video_.isOpened()) video_.release();  // writes the container's index
    } catch (const cv::Exception&) {
    }
    if (fbo_ != 0) glDeleteFramebuffers(1, &fbo_);
    if (colour_ != 0) glDeleteRenderbuffers(1, &colour_);
  }

  Status init() {
    if (eglGetCurrentContext() == EGL_NO_CONTEXT) {
      return fail(Errc::invalid_argument,
                  "the headless display needs a current GLES 3 context (make one first, e.g. "
                  "render::HeadlessGl::create())");
    }
    const ImageSize s = options_.size;
    if (s.width <= 0 || s.height <= 0 || s.width > 16384 || s.height > 16384) {
      return fail(Errc::invalid_argument, "headless size " + std::to_string(s.width) + "x" +
                                              std::to_string(s.height) + " must be 1 to 16384 a side");
    }
    if (!options_.png_pattern.empty()) {
      auto p = parse_pattern(options_.png_pattern);
      if (!p) return tl::unexpected(p.error());
      pattern_ = *p;
      if (auto ok = ensure_writable_dir(options_.png_pattern, "PNG frames"); !ok) return ok;
    }
    if (!options_.video_path.empty()) {
      if (auto ok = open_video(); !ok) return ok;
    }
    glGenRenderbuffers(1, &colour_);
    glBindRenderbuffer(GL_RENDERBUFFER, colour_);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, s.width, s.height);
    GLint bound = 0;
    glGetIntegerv(GL_FRAMEBUFFER_BINDING, &bound);
    glGenFramebuffers(1, &fbo_);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, colour_);
    const bool complete = glCheckFramebufferStatus(GL_FRAMEBUFFER) == GL_FRAMEBUFFER_COMPLETE;
    glBindFramebuffer(GL_FRAMEBUFFER, static_cast<GLuint>(bound));
    if (!complete) return fail(Errc::device, "the headless display's RGBA8 framebuffer is not complete");
    return {};
  }

  ImageSize size() const override { return options_.size; }

  Status present(unsigned gl_framebuffer, ImageSize size) override {
    if (auto ok = detail::blit_letterboxed(gl_framebuffer, size, fbo_, options_.size); !ok) return ok;
    if (!pattern_ && !video_.isOpened()) {  // no files: a sink for benchmarks, no read-back
      stats_.presented(monotonic_ns());
      return {};
    }
    detail::read_rgba_top_down(fbo_, options_.size, rgba_);
    try {
      const cv::Mat rgba(options_.size.height, options_.size.width, CV_8UC4, rgba_.data());
      cv::cvtColor(rgba, bgr_, cv::COLOR_RGBA2BGR);
      if (pattern_) {
        if (auto ok = write_png(pattern_->format(stats_.stats().frames)); !ok) return ok;
      }
      if (video_.isOpened()) video_.write(bgr_);
    } catch (const cv::Exception& e) {
      return fail(Errc::io, "headless display: OpenCV failed: " + std::string(e.what()));
    }
    stats_.presented(monotonic_ns());
    return {};
  }

  std::string describe() const override {
    std::string out = "headless " + std::to_string(options_.size.width) + "x" +
                      std::to_string(options_.size.height);
    if (pattern_) out += " " + options_.png_pattern;
    if (video_.isOpened()) out += " " + options_.video_path + " (" + codec_ + ")";
    return out;
  }

  PresentStats stats() const override { return stats_.stats(); }

 private:
  Status open_video() {
    const fs::path path = options_.video_path;
    auto codec = codec_for(path);
    if (!codec) return tl::unexpected(codec.error());
    if (!(options_.fps > 0 && options_.fps <= 1000)) {
      return fail(Errc::invalid_argument,
                  "video fps " + std::to_string(options_.fps) + " must be in (0, 1000]");
    }
    if (auto ok = ensure_writable_dir(path, "video"); !ok) return ok;
    const char* f = codec->fourcc;
    codec_ = std::string(f) + ", " + codec->name;
    try {
      video_.open(path.string(), cv::CAP_FFMPEG, cv::VideoWriter::fourcc(f[0], f[1], f[2], f[3]),
                  options_.fps, cv::Size(options_.size.width, options_.size.height), true);
    } catch (const cv::Exception&) {
    }
    if (!video_.isOpened()) {
      return fail(Errc::io, "cannot open the video writer for " + path.string() + " (codec " + codec_ +
                                ", OpenCV's FFmpeg backend): is OpenCV built with FFmpeg?");
    }
    return {};
  }

  // A reader never sees half a PNG: temp file, then rename over the name.
  Status write_png(const std::string& path) {
    if (!cv::imencode(".png", bgr_, png_)) return fail(Errc::io, "cannot encode the PNG for " + path);
    const std::string tmp = path + ".tmp";
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (f == nullptr) return fail(Errc::io, "cannot write " + tmp + ": " + std::strerror(errno));
    const bool written = std::fwrite(png_.data(), 1, png_.size(), f) == png_.size();
    if (std::fclose(f) != 0 || !written) {
      std::remove(tmp.c_str());
      return fail(Errc::io, "cannot write " + tmp + ": " + std::strerror(errno));
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0) {
      std::remove(tmp.c_str());
      return fail(Errc::io, "cannot rename " + tmp + " to " + path + ": " + std::strerror(errno));
    }
    return {};
  }

  HeadlessOptions options_;
  std::optional<FramePattern> pattern_;
  cv::VideoWriter video_;
  std::string codec_;
  GLuint fbo_ = 0, colour_ = 0;
  std::vector<std::uint8_t> rgba_, png_;
  cv::Mat bgr_;
  detail::StatsRecorder stats_;
};

}  // namespace

Result<std::unique_ptr<Display>> open_headless(const HeadlessOptions& options) {
  auto display = std::make_unique<HeadlessDisplay>(options);
  if (auto ok = display->init(); !ok) return tl::unexpected(ok.error());
  return display;
}

}  // namespace arkiosk::display
