#pragma once
// The camera frame on the GPU: each plane uploaded into its own texture in the camera's
// layout (the shader converts YUV), or a dmabuf imported as an external EGL image with
// no copy where EGL offers EGL_EXT_image_dma_buf_import. A dmabuf frame that is also
// mapped is uploaded where the import is not offered or is refused (a GPU that cannot
// import another device's memory: virtio-gpu on Linux 6.1 and the camera's own buffers);
// a refused buffer is not tried again until forget_dmabufs().
#include <GLES3/gl3.h>

#include <array>
#include <cstdint>
#include <vector>

#include "arkiosk/render/video_frame.hpp"

namespace arkiosk::render::detail {

class VideoTextures {
 public:
  VideoTextures();  // needs a current context
  ~VideoTextures();
  VideoTextures(const VideoTextures&) = delete;
  VideoTextures& operator=(const VideoTextures&) = delete;

  bool dmabuf_import() const { return import_ != nullptr; }
  // Uploads (or imports) the frame. Fails naming what is wrong with it, or why a frame
  // that is only in dmabufs could not be imported.
  Status update(const VideoFrame& frame);
  const VideoPathStats& stats() const { return stats_; }
  // Binds the planes to texture units 0..2, or the external image to unit 0.
  void bind() const;
  bool external() const { return external_; }
  // Drops every imported image: the camera's buffers were freed or reallocated.
  void forget_dmabufs();

  struct Import;  // EGL entry points, in the source file

 private:
  std::array<GLuint, 3> planes_{};
  std::array<ImageSize, 3> held_{};
  std::array<GLint, 3> held_internal_{};
  // What identifies an imported buffer. fd numbers are reused once a camera frees its
  // buffers, so each plane's file is named by (device, inode), with the whole layout.
  struct Signature {
    std::array<std::uint64_t, 3> device{}, inode{};
    std::array<std::uint32_t, 3> offset{}, stride{};
    int format = 0, width = 0, height = 0;
    std::uint64_t modifier = 0;
    bool operator==(const Signature&) const = default;
  };
  struct Imported {
    Signature signature;
    void* image;  // EGLImage
    GLuint texture;
  };
  Result<Signature> signature_of(const VideoFrame& frame) const;
  Status import(const VideoFrame& frame, const Signature& signature);
  void upload_planes(const VideoFrame& frame);

  std::vector<Imported> imported_;  // most recent last
  std::vector<Signature> refused_;  // buffers EGL would not import: uploaded instead
  VideoPathStats stats_;
  GLuint current_external_ = 0;
  bool external_ = false;
  Import* import_ = nullptr;
};

}  // namespace arkiosk::render::detail
