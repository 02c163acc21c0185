// The KMS display, the box's output: DRM atomic modesetting, buffers from a GBM surface,
// GLES 3 through EGL on the GBM platform (the shape of kmscube's atomic mode).
//
// Per present: blit into the EGL surface, a native fence after the draw, swap, lock the
// new front buffer (an FB per buffer, cached on the bo), wait for the previous commit's
// out-fence, then one atomic commit: the plane's FB_ID with the GPU fence as IN_FENCE_FD
// (the flip waits for the GPU, not the CPU), and OUT_FENCE_PTR on the CRTC (signalled
// once the new frame is on screen). The first commit sets the mode (ALLOW_MODESET); the
// others are NONBLOCK page flips. See docs/display.md.
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GLES3/gl3.h>
#include <drm_fourcc.h>
#include <fcntl.h>
#include <gbm.h>
#include <poll.h>
#include <unistd.h>
#include <xf86drm.h>
#include <xf86drmMode.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>

#include "arkiosk/display/display.hpp"
#include "arkiosk/display/kms_selection.hpp"
#include "dumb_buffers.hpp"
#include "gl_blit.hpp"
#include "present_stats.hpp"

namespace arkiosk::display {
namespace {

std::string errno_text(int e = errno) { return std::strerror(e); }

// A commit refused with EACCES means another process holds DRM master.
std::string commit_hint(int e) {
  if (e == EACCES || e == EPERM)
    return " (another process is DRM master: stop the desktop or the other arkiosk)";
  if (e == EINVAL) return " (the driver refused this configuration)";
  return "";
}

// The vertical refresh in mHz, as the kernel's drm_mode_vrefresh() counts it.
int refresh_mhz(const drmModeModeInfo& m) {
  if (m.htotal == 0 || m.vtotal == 0) return static_cast<int>(m.vrefresh) * 1000;
  double hz = m.clock * 1000.0 / (static_cast<double>(m.htotal) * m.vtotal);
  if (m.flags & DRM_MODE_FLAG_INTERLACE) hz *= 2;
  if (m.flags & DRM_MODE_FLAG_DBLSCAN) hz /= 2;
  if (m.vscan > 1) hz /= m.vscan;
  return static_cast<int>(std::lround(hz * 1000));
}

// Property ids of one KMS object, by name.
class Properties {
 public:
  static Result<Properties> of(int fd, std::uint32_t id, std::uint32_t type, const std::string& what) {
    drmModeObjectProperties* props = drmModeObjectGetProperties(fd, id, type);
    if (props == nullptr)
      return fail(Errc::device, "cannot read the properties of " + what + ": " + errno_text());
    Properties out;
    for (std::uint32_t i = 0; i < props->count_props; ++i) {
      if (drmModePropertyRes* p = drmModeGetProperty(fd, props->props[i])) {
        out.ids_[p->name] = {p->prop_id, props->prop_values[i]};
        drmModeFreeProperty(p);
      }
    }
    drmModeFreeObjectProperties(props);
    out.what_ = what;
    return out;
  }
  std::uint32_t id(const std::string& name) const {
    auto it = ids_.find(name);
    return it == ids_.end() ? 0 : it->second.first;
  }
  std::uint64_t value(const std::string& name) const {
    auto it = ids_.find(name);
    return it == ids_.end() ? 0 : it->second.second;
  }
  Status require(std::initializer_list<const char*> names) const {
    for (const char* n : names)
      if (id(n) == 0) return fail(Errc::device, what_ + " has no atomic property " + n);
    return {};
  }

 private:
  std::map<std::string, std::pair<std::uint32_t, std::uint64_t>> ids_;
  std::string what_;
};

// The card's resources as plain structs for choose_output(), plus the raw modes.
struct Card {
  KmsResources resources;
  std::vector<std::vector<drmModeModeInfo>> modes;  // parallel to resources.connectors
};

Result<Card> gather(int fd, const std::string& path) {
  drmModeRes* res = drmModeGetResources(fd);
  if (res == nullptr) return fail(Errc::device, path + " has no KMS resources: " + errno_text());
  Card card;
  for (int i = 0; i < res->count_crtcs; ++i) card.resources.crtcs.push_back(res->crtcs[i]);
  for (int i = 0; i < res->count_connectors; ++i) {
    drmModeConnector* c = drmModeGetConnector(fd, res->connectors[i]);
    if (c == nullptr) continue;
    KmsConnector k;
    k.id = c->connector_id;
    k.type = c->connector_type;
    k.type_id = c->connector_type_id;
    k.connection = c->connection == DRM_MODE_CONNECTED      ? Connection::connected
                   : c->connection == DRM_MODE_DISCONNECTED ? Connection::disconnected
                                                            : Connection::unknown;
    std::vector<drmModeModeInfo> raw;
    for (int m = 0; m < c->count_modes; ++m) {
      const drmModeModeInfo& mode = c->modes[m];
      k.modes.push_back({mode.hdisplay, mode.vdisplay, refresh_mhz(mode),
                         (mode.type & DRM_MODE_TYPE_PREFERRED) != 0,
                         (mode.flags & DRM_MODE_FLAG_INTERLACE) != 0});
      raw.push_back(mode);
    }
    for (int e = 0; e < c->count_encoders; ++e) {
      if (drmModeEncoder* enc = drmModeGetEncoder(fd, c->encoders[e])) {
        k.possible_crtcs |= enc->possible_crtcs;
        if (enc->encoder_id == c->encoder_id) k.current_crtc_id = enc->crtc_id;
        drmModeFreeEncoder(enc);
      }
    }
    drmModeFreeConnector(c);
    card.resources.connectors.push_back(std::move(k));
    card.modes.push_back(std::move(raw));
  }
  drmModeFreeResources(res);

  drmModePlaneRes* planes = drmModeGetPlaneResources(fd);
  if (planes == nullptr) return fail(Errc::device, path + " lists no planes: " + errno_text());
  for (std::uint32_t i = 0; i < planes->count_planes; ++i) {
    drmModePlane* p = drmModeGetPlane(fd, planes->planes[i]);
    if (p == nullptr) continue;
    KmsPlane k;
    k.id = p->plane_id;
    k.possible_crtcs = p->possible_crtcs;
    k.formats.assign(p->formats, p->formats + p->count_formats);
    drmModeFreePlane(p);
    auto props = Properties::of(fd, k.id, DRM_MODE_OBJECT_PLANE, "plane " + std::to_string(k.id));
    if (!props) continue;
    const std::uint64_t type = props->value("type");
    k.type = type == DRM_PLANE_TYPE_PRIMARY  ? PlaneType::primary
             : type == DRM_PLANE_TYPE_CURSOR ? PlaneType::cursor
                                             : PlaneType::overlay;
    card.resources.planes.push_back(std::move(k));
  }
  drmModeFreePlaneResources(planes);
  return card;
}

// Opens a card for atomic modesetting: O_CLOEXEC, universal planes, atomic.
Result<int> open_card(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDWR | O_CLOEXEC);
  if (fd < 0) {
    return fail(errno == ENOENT ? Errc::not_found : Errc::io,
                "cannot open DRM device " + path + ": " + errno_text());
  }
  drmVersion* v = drmGetVersion(fd);
  if (v == nullptr) {
    ::close(fd);
    return fail(Errc::invalid_argument, path + " is not a DRM device");
  }
  const std::string driver = v->name != nullptr ? v->name : "?";
  drmFreeVersion(v);
  if (drmSetClientCap(fd, DRM_CLIENT_CAP_UNIVERSAL_PLANES, 1) != 0 ||
      drmSetClientCap(fd, DRM_CLIENT_CAP_ATOMIC, 1) != 0) {
    ::close(fd);
    return fail(Errc::device, path + " (driver " + driver +
                                  ") does not offer atomic modesetting, which the KMS display needs");
  }
  return fd;
}

// The framebuffer of a GBM buffer, created once and kept on the bo: GBM destroys it with
// the bo (the surface recycles a few buffers, so this runs a few times per run).
struct BoFb {
  int fd;
  std::uint32_t fb_id;
};

void destroy_bo_fb(gbm_bo*, void* data) {
  auto* fb = static_cast<BoFb*>(data);
  if (fb->fb_id != 0) drmModeRmFB(fb->fd, fb->fb_id);
  delete fb;
}

Result<std::uint32_t> fb_for(int fd, gbm_bo* bo) {
  if (auto* fb = static_cast<BoFb*>(gbm_bo_get_user_data(bo))) return fb->fb_id;
  std::uint32_t handles[4] = {}, strides[4] = {}, offsets[4] = {};
  std::uint64_t modifiers[4] = {};
  const std::uint64_t modifier = gbm_bo_get_modifier(bo);
  const int planes = std::min(gbm_bo_get_plane_count(bo), 4);
  for (int i = 0; i < planes; ++i) {
    handles[i] = gbm_bo_get_handle_for_plane(bo, i).u32;
    strides[i] = gbm_bo_get_stride_for_plane(bo, i);
    offsets[i] = gbm_bo_get_offset(bo, i);
    modifiers[i] = modifier;
  }
  // Scan out as XR24 even from an AR24 surface: the same bytes, alpha ignored.
  std::uint32_t id = 0;
  int rc = -1;
  if (modifier != DRM_FORMAT_MOD_INVALID) {
    rc = drmModeAddFB2WithModifiers(fd, gbm_bo_get_width(bo), gbm_bo_get_height(bo), DRM_FORMAT_XRGB8888,
                                    handles, strides, offsets, modifiers, &id, DRM_MODE_FB_MODIFIERS);
  }
  // A kernel or driver without modifier support: the implicit layout, but only for a
  // buffer that has no other (a tiled or compressed one would scan out as garbage).
  if (rc != 0 && (modifier == DRM_FORMAT_MOD_INVALID || modifier == DRM_FORMAT_MOD_LINEAR)) {
    rc = drmModeAddFB2(fd, gbm_bo_get_width(bo), gbm_bo_get_height(bo), DRM_FORMAT_XRGB8888, handles,
                       strides, offsets, &id, 0);
  }
  if (rc != 0) return fail(Errc::device, "cannot make a KMS framebuffer of a GBM buffer: " + errno_text());
  gbm_bo_set_user_data(bo, new BoFb{fd, id}, destroy_bo_fb);
  return id;
}

bool has_extension(EGLDisplay display, const char* name) {
  const char* all = eglQueryString(display, EGL_EXTENSIONS);
  if (all == nullptr) return false;
  const std::size_t n = std::strlen(name);
  for (const char* p = std::strstr(all, name); p != nullptr; p = std::strstr(p + 1, name))
    if ((p == all || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
  return false;
}

class KmsDisplay final : public Display {
 public:
  KmsDisplay(int fd, std::string path, int flip_timeout_ms)
      : fd_(fd), path_(std::move(path)), flip_timeout_ms_(flip_timeout_ms) {}
  ~KmsDisplay() override;

  Status init(const Card& card, const OutputChoice& choice);
  ImageSize size() const override { return {mode_.hdisplay, mode_.vdisplay}; }
  Status present(unsigned gl_framebuffer, ImageSize size) override;
  std::string describe() const override { return description_; }
  PresentStats stats() const override { return stats_.stats(); }
  DmabufAllocator buffer_allocator(std::string* why_not) const override {
    return dumb_buffer_allocator(fd_, path_, why_not);
  }

 private:
  Status init_egl();
  Status wait_for_flip();
  void release(gbm_bo*& bo) {
    if (bo != nullptr) gbm_surface_release_buffer(surface_, bo);
    bo = nullptr;
  }

  int fd_;
  std::string path_, description_;
  int flip_timeout_ms_;
  drmModeModeInfo mode_{};
  std::uint32_t connector_ = 0, crtc_ = 0, plane_ = 0, mode_blob_ = 0;
  Properties connector_props_, crtc_props_, plane_props_;
  drmModeCrtc* saved_crtc_ = nullptr;  // what the console showed, put back at the end

  gbm_device* gbm_ = nullptr;
  gbm_surface* surface_ = nullptr;
  EGLDisplay egl_ = EGL_NO_DISPLAY;
  EGLContext context_ = EGL_NO_CONTEXT;
  EGLSurface egl_surface_ = EGL_NO_SURFACE;
  PFNEGLCREATESYNCKHRPROC create_sync_ = nullptr;  // EGL_ANDROID_native_fence_sync, when offered
  PFNEGLDESTROYSYNCKHRPROC destroy_sync_ = nullptr;
  PFNEGLDUPNATIVEFENCEFDANDROIDPROC dup_fence_ = nullptr;

  gbm_bo* on_screen_ = nullptr;  // scanned out now
  gbm_bo* pending_ = nullptr;    // committed, on screen once out_fence_ signals
  int out_fence_ = -1;
  bool mode_set_ = false;
  detail::StatsRecorder stats_;
};

Status KmsDisplay::init(const Card& card, const OutputChoice& choice) {
  const KmsConnector& c = card.resources.connectors[choice.connector];
  mode_ = card.modes[choice.connector][choice.mode];
  connector_ = c.id;
  crtc_ = card.resources.crtcs[choice.crtc];
  plane_ = card.resources.planes[choice.plane].id;
  const std::string name = connector_name(c.type, c.type_id);
  description_ = "kms " + path_ + " " + name + " " + mode_name(c.modes[choice.mode]);
  stats_ = detail::StatsRecorder(c.modes[choice.mode].refresh_mhz / 1000.0);

  auto cp = Properties::of(fd_, connector_, DRM_MODE_OBJECT_CONNECTOR, "connector " + name);
  auto rp = Properties::of(fd_, crtc_, DRM_MODE_OBJECT_CRTC, "CRTC " + std::to_string(crtc_));
  auto pp = Properties::of(fd_, plane_, DRM_MODE_OBJECT_PLANE, "plane " + std::to_string(plane_));
  if (!cp) return tl::unexpected(cp.error());
  if (!rp) return tl::unexpected(rp.error());
  if (!pp) return tl::unexpected(pp.error());
  connector_props_ = *cp;
  crtc_props_ = *rp;
  plane_props_ = *pp;
  if (auto ok = connector_props_.require({"CRTC_ID"}); !ok) return ok;
  if (auto ok = crtc_props_.require({"MODE_ID", "ACTIVE", "OUT_FENCE_PTR"}); !ok) return ok;
  if (auto ok = plane_props_.require({"FB_ID", "CRTC_ID", "SRC_X", "SRC_Y", "SRC_W", "SRC_H", "CRTC_X",
                                      "CRTC_Y", "CRTC_W", "CRTC_H"});
      !ok)
    return ok;
  if (drmModeCreatePropertyBlob(fd_, &mode_, sizeof mode_, &mode_blob_) != 0) {
    return fail(Errc::device, "cannot create the mode blob on " + path_ + ": " + errno_text());
  }
  saved_crtc_ = drmModeGetCrtc(fd_, crtc_);
  return init_egl();
}

Status KmsDisplay::init_egl() {
  gbm_ = gbm_create_device(fd_);
  if (gbm_ == nullptr) return fail(Errc::device, "GBM cannot use " + path_ + ": " + errno_text());
  auto get_display =
      reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
  auto create_surface = reinterpret_cast<PFNEGLCREATEPLATFORMWINDOWSURFACEEXTPROC>(
      eglGetProcAddress("eglCreatePlatformWindowSurfaceEXT"));
  if (get_display == nullptr || create_surface == nullptr) {
    return fail(Errc::device, "EGL has no EGL_EXT_platform_base: cannot use the GBM platform");
  }
  egl_ = get_display(EGL_PLATFORM_GBM_KHR, gbm_, nullptr);
  if (egl_ == EGL_NO_DISPLAY || !eglInitialize(egl_, nullptr, nullptr)) {
    return fail(Errc::device,
                "no EGL display on GBM for " + path_ + " (is the GPU's Mesa driver installed?)");
  }
  if (!eglBindAPI(EGL_OPENGL_ES_API)) return fail(Errc::device, "EGL cannot bind OpenGL ES");

  // A config whose native visual is the GBM format: XR24, else AR24 (same bytes).
  const EGLint attribs[] = {EGL_SURFACE_TYPE, EGL_WINDOW_BIT, EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8,
                            EGL_BLUE_SIZE, 8, EGL_RENDERABLE_TYPE, EGL_OPENGL_ES3_BIT, EGL_NONE};
  EGLint count = 0;
  eglChooseConfig(egl_, attribs, nullptr, 0, &count);
  std::vector<EGLConfig> configs(static_cast<std::size_t>(std::max(count, 0)));
  eglChooseConfig(egl_, attribs, configs.data(), count, &count);
  EGLConfig config = nullptr;
  std::uint32_t format = 0;
  for (std::uint32_t want : {GBM_FORMAT_XRGB8888, GBM_FORMAT_ARGB8888}) {
    for (EGLConfig candidate : configs) {
      EGLint visual = 0;
      EGLint samples = 0;  // a multisampled surface cannot take the letterbox blit
      if (eglGetConfigAttrib(egl_, candidate, EGL_NATIVE_VISUAL_ID, &visual) &&
          static_cast<std::uint32_t>(visual) == want && eglGetConfigAttrib(egl_, candidate, EGL_SAMPLES, &samples) &&
          samples == 0) {
        config = candidate;
        format = want;
        break;
      }
    }
    if (config != nullptr) break;
  }
  if (config == nullptr) {
    return fail(Errc::device, "EGL on " + path_ + " has no GLES 3 window config for XR24 or AR24");
  }

  surface_ = gbm_surface_create(gbm_, mode_.hdisplay, mode_.vdisplay, format,
                                GBM_BO_USE_SCANOUT | GBM_BO_USE_RENDERING);
  if (surface_ == nullptr) {
    return fail(Errc::device, "GBM cannot make a " + std::to_string(mode_.hdisplay) + "x" +
                                  std::to_string(mode_.vdisplay) + " scanout surface on " + path_);
  }
  egl_surface_ = create_surface(egl_, config, surface_, nullptr);
  if (egl_surface_ == EGL_NO_SURFACE)
    return fail(Errc::device, "EGL cannot make a window surface on the GBM surface");
  const EGLint context_attribs[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_NONE};
  context_ = eglCreateContext(egl_, config, EGL_NO_CONTEXT, context_attribs);
  if (context_ == EGL_NO_CONTEXT)
    return fail(Errc::device, "cannot create an OpenGL ES 3 context on " + path_);
  if (!eglMakeCurrent(egl_, egl_surface_, egl_surface_, context_)) {
    return fail(Errc::device, "cannot make the KMS display's GLES context current");
  }
  if (has_extension(egl_, "EGL_ANDROID_native_fence_sync")) {
    create_sync_ = reinterpret_cast<PFNEGLCREATESYNCKHRPROC>(eglGetProcAddress("eglCreateSyncKHR"));
    destroy_sync_ = reinterpret_cast<PFNEGLDESTROYSYNCKHRPROC>(eglGetProcAddress("eglDestroySyncKHR"));
    dup_fence_ = reinterpret_cast<PFNEGLDUPNATIVEFENCEFDANDROIDPROC>(
        eglGetProcAddress("eglDupNativeFenceFDANDROID"));
    if (destroy_sync_ == nullptr || dup_fence_ == nullptr) create_sync_ = nullptr;  // all three or none
  }
  return {};
}

// Blocks until the previous commit is on screen (its out-fence signals); then the buffer
// it replaced is free for GBM to hand out again. A NONBLOCK commit made while another is
// pending would fail with EBUSY.
Status KmsDisplay::wait_for_flip() {
  if (out_fence_ < 0) return {};
  const TimeNs start = monotonic_ns();
  pollfd p{out_fence_, POLLIN, 0};
  int rc = 0;
  do rc = ::poll(&p, 1, flip_timeout_ms_);
  while (rc < 0 && errno == EINTR);
  stats_.waited(static_cast<double>(monotonic_ns() - start) * 1e-6);
  // Until the fence signals the flip is still pending: keep the fence and both buffers,
  // so a later present waits again instead of committing over it (EBUSY, a leaked bo).
  if (rc == 0) {
    return fail(Errc::timeout, "the page flip on " + path_ + " CRTC " + std::to_string(crtc_) +
                                   " did not complete within " + std::to_string(flip_timeout_ms_) + " ms");
  }
  if (rc < 0) return fail(Errc::device, "waiting for the page flip on " + path_ + ": " + errno_text());
  ::close(out_fence_);
  out_fence_ = -1;
  release(on_screen_);
  on_screen_ = pending_;
  pending_ = nullptr;
  return {};
}

Status KmsDisplay::present(unsigned gl_framebuffer, ImageSize frame) {
  if (eglGetCurrentContext() != context_) eglMakeCurrent(egl_, egl_surface_, egl_surface_, context_);
  // Mesa's GBM surface has four buffers and this holds at most three; a GBM with fewer
  // gets one back by waiting for the pending flip before drawing.
  if (!gbm_surface_has_free_buffers(surface_)) {
    if (auto ok = wait_for_flip(); !ok) return ok;
  }
  if (auto ok = detail::blit_letterboxed(gl_framebuffer, frame, 0, size()); !ok) return ok;

  // A fence after the draw; its fd (valid once the swap has flushed) holds the flip back
  // until the GPU is done, without the CPU waiting.
  EGLSyncKHR gpu_done = EGL_NO_SYNC_KHR;
  if (create_sync_ != nullptr) {
    const EGLint attribs[] = {EGL_SYNC_NATIVE_FENCE_FD_ANDROID, EGL_NO_NATIVE_FENCE_FD_ANDROID, EGL_NONE};
    gpu_done = create_sync_(egl_, EGL_SYNC_NATIVE_FENCE_ANDROID, attribs);
  }
  if (!eglSwapBuffers(egl_, egl_surface_)) {
    if (gpu_done != EGL_NO_SYNC_KHR) destroy_sync_(egl_, gpu_done);
    return fail(Errc::device, "eglSwapBuffers failed on " + path_ + " (EGL error " +
                                  std::to_string(eglGetError()) + ")");
  }
  int in_fence = -1;
  if (gpu_done != EGL_NO_SYNC_KHR) {
    in_fence = dup_fence_(egl_, gpu_done);
    destroy_sync_(egl_, gpu_done);
  }
  struct FdCloser {  // the kernel takes its own reference to the in-fence
    int& fd;
    ~FdCloser() { if (fd >= 0) ::close(fd); }
  } close_in_fence{in_fence};

  gbm_bo* bo = gbm_surface_lock_front_buffer(surface_);
  if (bo == nullptr) return fail(Errc::device, "GBM has no front buffer after the swap on " + path_);
  auto fb = fb_for(fd_, bo);
  if (!fb) {
    gbm_surface_release_buffer(surface_, bo);
    return tl::unexpected(fb.error());
  }
  if (auto ok = wait_for_flip(); !ok) {
    gbm_surface_release_buffer(surface_, bo);
    return ok;
  }

  drmModeAtomicReq* req = drmModeAtomicAlloc();
  if (req == nullptr) {
    gbm_surface_release_buffer(surface_, bo);
    return fail(Errc::device, "out of memory for an atomic KMS request");
  }
  const auto add = [&](std::uint32_t object, const Properties& props, const char* name, std::uint64_t value) {
    drmModeAtomicAddProperty(req, object, props.id(name), value);
  };
  const std::uint32_t w = mode_.hdisplay, h = mode_.vdisplay;
  std::uint32_t flags = DRM_MODE_ATOMIC_NONBLOCK;
  if (!mode_set_) {  // the first commit lights the pipe: mode, active, connector to CRTC
    add(connector_, connector_props_, "CRTC_ID", crtc_);
    add(crtc_, crtc_props_, "MODE_ID", mode_blob_);
    add(crtc_, crtc_props_, "ACTIVE", 1);
    flags = DRM_MODE_ATOMIC_ALLOW_MODESET;
  }
  add(plane_, plane_props_, "FB_ID", *fb);
  add(plane_, plane_props_, "CRTC_ID", crtc_);
  add(plane_, plane_props_, "SRC_X", 0);
  add(plane_, plane_props_, "SRC_Y", 0);
  add(plane_, plane_props_, "SRC_W", std::uint64_t{w} << 16);  // 16.16 fixed point
  add(plane_, plane_props_, "SRC_H", std::uint64_t{h} << 16);
  add(plane_, plane_props_, "CRTC_X", 0);
  add(plane_, plane_props_, "CRTC_Y", 0);
  add(plane_, plane_props_, "CRTC_W", w);
  add(plane_, plane_props_, "CRTC_H", h);
  if (in_fence >= 0 && plane_props_.id("IN_FENCE_FD") != 0)
    add(plane_, plane_props_, "IN_FENCE_FD", static_cast<std::uint64_t>(in_fence));
  add(crtc_, crtc_props_, "OUT_FENCE_PTR", reinterpret_cast<std::uintptr_t>(&out_fence_));
  const int rc = drmModeAtomicCommit(fd_, req, flags, nullptr);
  const int commit_errno = errno;
  drmModeAtomicFree(req);
  if (rc != 0) {
    out_fence_ = -1;
    gbm_surface_release_buffer(surface_, bo);
    return fail(Errc::device, std::string(mode_set_ ? "page flip" : "mode set") + " on " + description_ +
                                  " failed: " + errno_text(commit_errno) + commit_hint(commit_errno));
  }
  mode_set_ = true;
  pending_ = bo;
  stats_.presented(monotonic_ns());
  return {};
}

KmsDisplay::~KmsDisplay() {
  if (out_fence_ >= 0) (void)wait_for_flip();
  // Give the console its picture back (the kernel would on close too, if fbdev is on).
  if (saved_crtc_ != nullptr) {
    if (mode_set_ && saved_crtc_->buffer_id != 0 && saved_crtc_->mode_valid) {
      drmModeSetCrtc(fd_, saved_crtc_->crtc_id, saved_crtc_->buffer_id, saved_crtc_->x, saved_crtc_->y,
                     &connector_, 1, &saved_crtc_->mode);
    }
    drmModeFreeCrtc(saved_crtc_);
  }
  if (surface_ != nullptr) {
    release(pending_);
    release(on_screen_);
  }
  if (egl_ != EGL_NO_DISPLAY) {
    eglMakeCurrent(egl_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (context_ != EGL_NO_CONTEXT) eglDestroyContext(egl_, context_);
    if (egl_surface_ != EGL_NO_SURFACE) eglDestroySurface(egl_, egl_surface_);  // frees the bos: RmFB
    eglTerminate(egl_);
  }
  if (surface_ != nullptr) gbm_surface_destroy(surface_);
  if (gbm_ != nullptr) gbm_device_destroy(gbm_);
  if (mode_blob_ != 0) drmModeDestroyPropertyBlob(fd_, mode_blob_);
  ::close(fd_);
}

// Opens `path` and chooses the output on it, or says why it cannot.
Result<std::unique_ptr<Display>> open_on(const std::string& path, const KmsOptions& options) {
  auto fd = open_card(path);
  if (!fd) return tl::unexpected(fd.error());
  auto display = std::make_unique<KmsDisplay>(*fd, path, options.flip_timeout_ms);  // owns the fd now
  auto card = gather(*fd, path);
  if (!card) return tl::unexpected(card.error());
  auto choice = choose_output(card->resources, {options.connector, options.mode});
  if (!choice) return fail(choice.error().code, path + ": " + choice.error().message);
  if (auto ok = display->init(*card, *choice); !ok) return tl::unexpected(ok.error());
  return display;
}

}  // namespace

Result<std::unique_ptr<Display>> open_kms(const KmsOptions& options) {
  if (auto mode = parse_mode_request(options.mode); !mode) return tl::unexpected(mode.error());
  if (options.flip_timeout_ms <= 0) {
    return fail(Errc::invalid_argument, "flip_timeout_ms " + std::to_string(options.flip_timeout_ms) +
                                            " must be positive");
  }
  if (!options.device.empty()) return open_on(options.device, options);

  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory("/dev/dri", ec)) {
    return fail(Errc::not_found, "no DRM device: /dev/dri does not exist (no KMS driver is loaded; "
                                 "use the window or headless display on this machine)");
  }
  std::vector<std::string> cards;
  for (const auto& entry : fs::directory_iterator("/dev/dri", ec))
    if (entry.path().filename().string().rfind("card", 0) == 0) cards.push_back(entry.path().string());
  std::sort(cards.begin(), cards.end());
  if (cards.empty()) return fail(Errc::not_found, "no DRM device: /dev/dri has no card*");
  std::string reasons;
  for (const std::string& card : cards) {
    auto display = open_on(card, options);
    if (display) return display;
    reasons += "; " + display.error().message;
  }
  return fail(Errc::not_found, "no /dev/dri/card* can show connector '" + options.connector + "' mode '" +
                                   options.mode + "'" + reasons);
}

}  // namespace arkiosk::display
