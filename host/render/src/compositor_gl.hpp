#pragma once
// The compositor's GL objects and the passes of a frame (Compositor::render, in
// compositor_passes.cpp), private to host/render.
#include <GLES3/gl3.h>

#include <array>
#include <atomic>
#include <future>
#include <memory>
#include <optional>
#include <vector>

#include "arkiosk/render/compositor.hpp"
#include "gl_program.hpp"
#include "pbr_gl.hpp"
#include "video_textures.hpp"

namespace arkiosk::render {

struct GpuMesh {
  GLuint vao = 0, vbo = 0, ibo = 0;
  GLsizei count = 0;
  GLuint edge_vao = 0, edge_ibo = 0;  // feature edges, over the same vertices
  GLsizei edge_count = 0;
  GLuint bounds_vao = 0, bounds_vbo = 0, bounds_ibo = 0;  // the 12 edges of the bounds
  Eigen::AlignedBox3f bounds;
  float reach = 0;  // the farthest vertex from the bounds' centre: the mesh's bounding sphere
  bool closed = false;
  std::optional<detail::GpuLook> look;  // a glTF model's: drawn by pbr.frag, not lit.frag
};

struct Compositor::Gl {
  GLuint framebuffer = 0, colour = 0, depth = 0;  // the frame; depth is a texture to read back
  GLuint colour_only_framebuffer = 0;              // the frame's colour alone: draws that sample depth
  GLuint readback_framebuffer = 0, readback = 0;   // R32F copy of the depth buffer
  GLuint real_z_framebuffer = 0, real_z = 0, real_z_depth = 0;  // soft edges, model-based
  GLuint depth_map = 0;
  ImageSize depth_map_size;
  GLuint shadow_framebuffer = 0, shadow_map = 0;  // depth textures (shadow_pass.hpp): the virtual objects'
  GLuint shadow_real_framebuffer = 0, shadow_real_map = 0;  // and the real models'
  GLuint outline_vao = 0, outline_vbo = 0;          // the receivers' polygon on screen
  GLuint shadow_mask = 0, shadow_mask_framebuffer = 0;  // R8, half the frame's size a side: the shadows' alpha
  ImageSize shadow_mask_size;
  detail::LazyProgram shadow_apply;  // the mask, upsampled, darkens the frame
  int shadow_size = 0;
  Intrinsics intrinsics;
  std::unique_ptr<detail::VideoTextures> video;
  std::array<detail::LazyProgram, 4> lit;  // [2 * soft + textured]
  std::array<detail::LazyProgram, 2> pbr;  // [soft]
  detail::Environment environment;         // made by the first frame with a look
  detail::LazyProgram depth_only, background_external, depth_write, copy_depth, real_z_program, flat, depth_view,
      shadow_map_program;
  std::array<detail::LazyProgram, 3> shadow_receive;  // the models' depth buffer, their real_z, the depth map
  std::array<detail::LazyProgram, 4> background;      // one per PixelFormat
  GLuint empty_vao = 0;
  std::vector<GpuMesh> meshes;
  // Levels that keep their topology, built on a worker for a mesh whose first levels
  // came from the sloppy simplifier (lod.hpp); render() takes them up when done.
  struct Refined {
    std::vector<detail::LodLevel> levels;
    std::vector<std::uint32_t> indices;  // the mesh's own, then the levels'
    bool complete = false;                // not stopped part way
  };
  struct Refinement {
    std::size_t mesh = 0;
    std::shared_ptr<std::atomic<bool>> stop;
    std::future<Refined> result;
  };
  std::vector<Refinement> refinements;
  void adopt_refined(bool wait);  // takes up the finished ones (waits for all: wait)

  std::vector<detail::LazyProgram*> programs() {
    return {&lit[0], &lit[1], &lit[2], &lit[3], &pbr[0], &pbr[1], &depth_only, &background[0], &background[1], &background[2], &background[3], &background_external, &depth_write, &copy_depth, &real_z_program, &flat,
            &depth_view, &shadow_map_program, &shadow_receive[0], &shadow_receive[1], &shadow_receive[2], &shadow_apply};
  }
  // The first program that did not link, if a frame has drawn with one.
  Status programs_linked();
};

namespace detail {

struct Rect {
  int x = 0, y = 0, width = 0, height = 0;  // GL window coordinates
  bool empty() const { return width <= 0 || height <= 0; }
};

// What every pass of one frame reads.
struct Pass {
  Compositor::Gl& gl;
  const Frame& frame;
  const std::vector<Instance>& virtual_objects;  // the frame's, or the late ones (Frame::before_virtual)
  ImageSize size;
  const Mat4& projection;
  ClipRange clip;
  GLfloat viewport[2];
};

void draw_fullscreen(GLuint vao);
// The smallest rectangle holding both (either may be empty), and one grown by `margin`
// pixels within the frame.
Rect united(const Rect& a, const Rect& b);
Rect grown(const Rect& r, int margin, ImageSize size);
// The window rectangle that holds every virtual object: the union of their projected
// bounding boxes (a box in front of the eye projects inside its corners' hull), grown by
// `margin` pixels. The whole frame if a box reaches behind the near plane.
Rect virtual_footprint(const Mat4& projection, ImageSize size, ClipRange clip, const std::vector<GpuMesh>& meshes,
                       const std::vector<Instance>& instances, int margin);

// The passes, in order. Every state the passes rely on is set first: the context is
// shared with overlays.
void reset_state(const Pass& p, bool composite);
// 1. The camera image, behind everything (composite only: a keyer gets black).
void background_pass(const Pass& p);
// 2. The real world: into the depth buffer (hard edges), or as camera Z in a texture the
// virtual objects sample (soft edges), within `region`; a depth map's texels under it
// uploaded first.
void upload_depth_region(const Pass& p, const Rect& region);
void real_pass(const Pass& p, const Rect& region, bool model, bool depth, bool soft);
// 3. The virtual objects, depth-tested against the real world (hard) or blended over the
// ramp (soft; premultiplied, so one blend serves composite and both keys).
void virtual_pass(const Pass& p, bool model, bool depth, bool soft);
// 4. The depth view, or the overlays on top of everything (wireframes, bounds).
void overlay_pass(const Pass& p, bool depth_view);
// The virtual objects' depth alone, over the whole frame (Compositor::render_depth).
void depth_only_pass(const Pass& p);

}  // namespace detail
}  // namespace arkiosk::render
