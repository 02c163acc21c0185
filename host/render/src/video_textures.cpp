#include "video_textures.hpp"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GLES2/gl2ext.h>

#include <sys/stat.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <string>

#include "gl_util.hpp"

namespace arkiosk::render::detail {

struct VideoTextures::Import {
  EGLDisplay display = EGL_NO_DISPLAY;
  bool modifiers = false;
  // llvmpipe (Mesa 22.3, through kms_swrast) imports an NV12 dmabuf and then samples it
  // wrong (its texture coordinates come back as the colour, measured on virtio-gpu),
  // while single-plane YUYV and RGB come out right: multi-plane frames are uploaded there.
  bool multi_plane = true;
  PFNEGLCREATEIMAGEKHRPROC create = nullptr;
  PFNEGLDESTROYIMAGEKHRPROC destroy = nullptr;
  PFNGLEGLIMAGETARGETTEXTURE2DOESPROC target = nullptr;
};

namespace {

bool has_word(const char* list, const char* word) {
  if (list == nullptr) return false;
  const std::size_t n = std::strlen(word);
  for (const char* p = std::strstr(list, word); p != nullptr; p = std::strstr(p + n, word))
    if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
  return false;
}

// The import path needs the EGL extension, and GL's external-image sampling.
VideoTextures::Import* find_import() {
  const EGLDisplay display = eglGetCurrentDisplay();
  if (display == EGL_NO_DISPLAY) return nullptr;
  const char* egl = eglQueryString(display, EGL_EXTENSIONS);
  const char* gl = reinterpret_cast<const char*>(glGetString(GL_EXTENSIONS));
  if (!has_word(egl, "EGL_EXT_image_dma_buf_import") || !has_word(gl, "GL_OES_EGL_image_external_essl3")) {
    return nullptr;
  }
  auto* i = new VideoTextures::Import;
  i->display = display;
  i->modifiers = has_word(egl, "EGL_EXT_image_dma_buf_import_modifiers");
  const char* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  i->multi_plane = renderer == nullptr || std::strncmp(renderer, "llvmpipe", 8) != 0;
  i->create = reinterpret_cast<PFNEGLCREATEIMAGEKHRPROC>(eglGetProcAddress("eglCreateImageKHR"));
  i->destroy = reinterpret_cast<PFNEGLDESTROYIMAGEKHRPROC>(eglGetProcAddress("eglDestroyImageKHR"));
  i->target = reinterpret_cast<PFNGLEGLIMAGETARGETTEXTURE2DOESPROC>(eglGetProcAddress("glEGLImageTargetTexture2DOES"));
  if (!i->create || !i->destroy || !i->target) {
    delete i;
    return nullptr;
  }
  return i;
}

std::string hex(int value) {
  char text[16];
  std::snprintf(text, sizeof text, "%04x", static_cast<unsigned>(value));
  return text;
}

constexpr std::size_t kMaxImported = 32;  // a camera cycles through its buffers: up to 32 (LibcameraOptions)

}  // namespace

VideoTextures::VideoTextures() : import_(find_import()) {
  glGenTextures(3, planes_.data());
  for (GLuint t : planes_) {
    glBindTexture(GL_TEXTURE_2D, t);
    set_nearest_clamp(GL_TEXTURE_2D);
  }
}

VideoTextures::~VideoTextures() {
  forget_dmabufs();
  glDeleteTextures(3, planes_.data());
  delete import_;
}

void VideoTextures::forget_dmabufs() {
  for (const Imported& i : imported_) {
    glDeleteTextures(1, &i.texture);
    import_->destroy(import_->display, i.image);
  }
  imported_.clear();
  refused_.clear();
  current_external_ = 0;
}

Result<VideoTextures::Signature> VideoTextures::signature_of(const VideoFrame& frame) const {
  Signature signature;
  signature.format = static_cast<int>(frame.format);
  signature.width = frame.size.width;
  signature.height = frame.size.height;
  signature.modifier = frame.modifier;
  for (int p = 0; p < plane_count(frame.format); ++p) {
    const auto i = static_cast<std::size_t>(p);
    struct stat st {};
    if (::fstat(frame.dmabuf[i].fd, &st) != 0) {
      return fail(Errc::invalid_argument, "dmabuf plane " + std::to_string(p) + ": fd " +
                                              std::to_string(frame.dmabuf[i].fd) + " is not open");
    }
    signature.device[i] = st.st_dev;
    signature.inode[i] = st.st_ino;
    signature.offset[i] = frame.dmabuf[i].offset;
    signature.stride[i] = frame.dmabuf[i].stride;
  }
  return signature;
}

Status VideoTextures::update(const VideoFrame& frame) {
  if (auto ok = check_video_frame(frame); !ok) return ok;
  bool mapped = frame.planes[0].data != nullptr;  // and so uploadable, with whole-pixel rows
  for (int p = 0; mapped && p < plane_count(frame.format); ++p) mapped = upload_stride_ok(frame, p);
  if (frame.is_dmabuf()) {
    if (import_ == nullptr && !mapped) {
      return fail(Errc::device,
                  "this GPU's EGL does not offer EGL_EXT_image_dma_buf_import with GL_OES_EGL_image_external_essl3;"
                  " map the camera buffer and pass its planes instead");
    }
    if (import_ != nullptr) {
      auto signature = signature_of(frame);
      if (!signature) return tl::unexpected(signature.error());
      if (std::find(refused_.begin(), refused_.end(), *signature) == refused_.end()) {
        Status imported;
        if (!import_->multi_plane && plane_count(frame.format) > 1) {
          imported = fail(Errc::device, std::string("llvmpipe samples imported multi-plane dmabufs (") +
                                            format_name(frame.format) + ") wrong" +
                                            (mapped ? ", so they are uploaded" : "; map the frame to upload it"));
        } else {
          imported = import(frame, *signature);
        }
        if (imported) {
          ++stats_.imported;
          return {};
        }
        if (!mapped) return imported;
        // Refused, but the frame is in memory too: upload it, and do not ask again.
        if (stats_.refused++ == 0) stats_.refusal = imported.error().message;
        if (refused_.size() == kMaxImported) refused_.erase(refused_.begin());
        refused_.push_back(*signature);
      }
    }
  }
  upload_planes(frame);
  ++stats_.uploaded;
  return {};
}

Status VideoTextures::import(const VideoFrame& frame, const Signature& signature) {
  for (auto i = imported_.begin(); i != imported_.end(); ++i)
    if (i->signature == signature) {
      current_external_ = i->texture;
      external_ = true;
      std::rotate(i, i + 1, imported_.end());  // most recently used last
      return {};
    }
  auto attributes = dmabuf_image_attributes(frame, import_->modifiers);
  if (!attributes) return tl::unexpected(attributes.error());
  EGLImageKHR image = import_->create(import_->display, EGL_NO_CONTEXT, EGL_LINUX_DMA_BUF_EXT, nullptr,
                                      attributes->data());
  if (image == EGL_NO_IMAGE_KHR) {
    return fail(Errc::device, "EGL refused to import dmabuf fd " + std::to_string(frame.dmabuf[0].fd) +
                                  " (EGL error 0x" + hex(eglGetError()) + ")");
  }
  GLuint texture = 0;
  glGenTextures(1, &texture);
  glBindTexture(GL_TEXTURE_EXTERNAL_OES, texture);
  set_nearest_clamp(GL_TEXTURE_EXTERNAL_OES);
  while (glGetError() != GL_NO_ERROR) {
  }
  import_->target(GL_TEXTURE_EXTERNAL_OES, image);
  if (glGetError() != GL_NO_ERROR) {
    glDeleteTextures(1, &texture);
    import_->destroy(import_->display, image);
    return fail(Errc::device, "GL cannot sample the imported dmabuf (glEGLImageTargetTexture2DOES)");
  }
  if (imported_.size() == kMaxImported) {
    glDeleteTextures(1, &imported_.front().texture);
    import_->destroy(import_->display, imported_.front().image);
    imported_.erase(imported_.begin());
  }
  imported_.push_back({signature, image, texture});
  current_external_ = texture;
  external_ = true;
  return {};
}

void VideoTextures::upload_planes(const VideoFrame& frame) {
  external_ = false;
  if (frame.format == PixelFormat::yuyv) {  // one RGBA8 texel per pixel pair: Y0 Cb Y1 Cr
    if (held_internal_[0] != GL_RGBA8) held_[0] = {};
    held_internal_[0] = GL_RGBA8;
    upload(planes_[0], held_[0], {frame.size.width / 2, frame.size.height}, frame.planes[0].stride / 4, GL_RGBA8,
           GL_RGBA, GL_UNSIGNED_BYTE, frame.planes[0].data);
    return;
  }
  for (int p = 0; p < plane_count(frame.format); ++p) {
    const auto i = static_cast<std::size_t>(p);
    const int bpp = bytes_per_pixel(frame.format, p);
    const GLint internal = bpp == 3 ? GL_RGB8 : bpp == 2 ? GL_RG8 : GL_R8;
    const GLenum format = bpp == 3 ? GL_RGB : bpp == 2 ? GL_RG : GL_RED;
    if (held_internal_[i] != internal) held_[i] = {};  // another layout: reallocate
    held_internal_[i] = internal;
    upload(planes_[i], held_[i], plane_size(frame.format, frame.size, p), frame.planes[i].stride / bpp, internal,
           format, GL_UNSIGNED_BYTE, frame.planes[i].data);
  }
}

void VideoTextures::bind() const {
  if (external_) {
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_EXTERNAL_OES, current_external_);
    return;
  }
  for (std::size_t i = 0; i < planes_.size(); ++i) {
    glActiveTexture(static_cast<GLenum>(GL_TEXTURE0 + i));
    glBindTexture(GL_TEXTURE_2D, planes_[i]);
  }
  glActiveTexture(GL_TEXTURE0);
}

}  // namespace arkiosk::render::detail
