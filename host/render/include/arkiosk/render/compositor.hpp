#pragma once
// The GLES 3 compositor: each frame, the camera image as the background, the real world
// into the depth buffer (model-based: registered meshes drawn depth-only; depth-based: a
// camera-space depth map written through gl_FragDepth with the same projection), then
// the virtual objects, depth-tested against it. Output modes for a display or a keyer.
//
// Everything is in the camera frame: instances carry T_camera_object. The projection is
// core's gl_projection(), so a virtual point lands on the pixel Eq. 1 gives.
// Needs a current GLES 3 context (HeadlessGl, or a display's) for its whole life.
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "arkiosk/core/camera.hpp"
#include "arkiosk/core/depth.hpp"
#include "arkiosk/core/error.hpp"
#include "arkiosk/core/gl_projection.hpp"
#include "arkiosk/render/gltf.hpp"
#include "arkiosk/render/light_estimate.hpp"
#include "arkiosk/render/mesh.hpp"
#include "arkiosk/render/modes.hpp"
#include "arkiosk/render/video_frame.hpp"

namespace arkiosk::render {

using arkiosk::DepthMap;  // core/depth.hpp

struct Instance {
  std::size_t mesh = 0;  // from Compositor::add_mesh
  Transform T_camera_object = Transform::Identity();
  Vec3 colour = Vec3(0.8, 0.8, 0.8);
  bool show_bounds = false;  // a virtual object's bounding box as lines
  Material material = Material::plain;
};

struct SoftEdges {
  double ramp_fraction = 0.015;  // ramp width as a fraction of Z (ARCore: 1-1.5 %)
  double min_ramp_m = 0.005;     // and never narrower than this
  double radius_px = 1.0;        // reach of the four taps around the pixel's own
};

// The light virtual objects with a glTF look are shaded by, in the camera frame (meshes
// without a look keep lit.frag's head light, as before glTF).
struct Lighting {
  Vec3 up_camera = Vec3(0.0, -1.0, 0.0);  // the room's up: orients the environment's ceiling and floor
  Vec3 to_light_camera = Vec3(-0.35, -0.8, -0.5).normalized();  // towards the directional light
  Vec3 light = Vec3(3.0, 3.0, 3.0);       // its illuminance, linear RGB
  Vec3 ambient = Vec3(1.0, 1.0, 1.0);     // scales the environment's light (the camera's light estimate)
  double exposure = 1.0;
};

// Shadows of the virtual objects on the real surfaces (the registered models, or the
// depth map's surface), from Lighting's directional light: a 512 x 512 shadow map
// fitted to the virtual objects, compared at four bilinear taps on a disc for a soft
// edge. A surface a registered real model already shades from the light (the floor
// under a table) gets none. They darken the camera image (composite) or are a black of
// that alpha (alpha key); a luma key cannot carry a darkening (black is what it keys
// out), so it has none, nor has the depth view.
struct Shadows {
  bool enabled = false;
  double opacity = 0.5;       // a full shadow's darkening: the share of the room's light the object blocks
  double penumbra_m = 0.012;  // the soft edge's width on the receiver
  double bias_m = 0.002;      // a receiver this close behind an occluder is still lit (contacts)
  double reach_m = 1.5;       // how far beyond the objects (along the light) a surface may receive
};

// The room's light seen by a camera at R_camera_world: the scenes' world has +Z up (the
// ceiling's light), and the directional light comes from above, a little from the
// room's -Y side (where the cameras stand).
Lighting room_lighting(const Mat3& R_camera_world);

struct Frame {
  Occlusion occlusion = Occlusion::model;
  OcclusionEdge edges = OcclusionEdge::hard;
  OutputMode mode = OutputMode::composite;
  std::optional<VideoFrame> video;     // composite: the background; none draws black
  const DepthMap* depth = nullptr;     // Occlusion::depth: the real world's depth
  std::vector<Instance> real;          // Occlusion::model: registered real objects
  std::vector<Instance> virtual_objects;
  double depth_bias_per_m = 0.0;       // the real surface pushed back by this fraction of Z
  SoftEdges soft;
  bool wireframe_real = false;         // the registered real models as lines (Fig. 4.1)
  Vec3 wireframe_colour = Vec3(0.1, 1.0, 0.2);
  Vec3 bounds_colour = Vec3(1.0, 0.9, 0.1);
  bool unlit = false;                  // virtual objects in flat colour (coverage tests)
  Lighting lighting;
  Shadows shadows;
  // The real world's depth matters only under virtual objects, so by default it is
  // written only inside their projected bounds. Set this to write it everywhere (a
  // read_camera_z of the real world); the depth view always does.
  bool real_depth_everywhere = false;
  double depth_view_far_m = 5.0;       // depth view: the Z drawn black
  // Motion to photon: called once, just before the virtual objects are drawn, when the
  // camera image and the real world have been rendered and waited for; it may move the
  // virtual objects (their T_camera_object) to the newest pose. The real world was drawn
  // under the objects' footprint before the call, grown by late_margin_px: a late pose
  // should differ from the one given by no more than that on screen.
  std::function<void(std::vector<Instance>& virtual_objects)> before_virtual;
  int late_margin_px = 16;
};

class Compositor {
 public:
  static Result<std::unique_ptr<Compositor>> create(const Intrinsics& intrinsics, ImageSize size,
                                                    ClipRange clip);
  ~Compositor();
  Compositor(const Compositor&) = delete;
  Compositor& operator=(const Compositor&) = delete;

  // Uploads a mesh to the GPU (with its feature edges and bounds for the overlays); the
  // index names it in Instance::mesh. A closed mesh has its back faces culled. With a
  // look (a glTF model's, parallel to the mesh's vertices) its parts are drawn with their
  // PBR materials under Frame::lighting; Instance::colour and material then do nothing.
  // A look of more than 65,536 triangles gets levels of detail (meshoptimizer), each
  // about half the one before, and each draw takes the coarsest whose geometric error
  // stays under 0.75 pixel at the object's nearest point (the shadow map: under a texel or a
  // quarter of the shadow's soft edge).
  std::size_t add_mesh(const Mesh& mesh, const PbrLook* look = nullptr);
  struct LevelOfDetail {
    std::size_t triangles = 0;
    double error_m = 0.0;  // the simplifier's geometric error (0: the mesh itself)
  };
  // The mesh's levels, finest first (one for a mesh without them).
  std::vector<LevelOfDetail> levels_of_detail(std::size_t mesh) const;
  // A part of over 200,000 triangles first gets its levels from the sloppy simplifier
  // (the load stays under 2 s; their error is about 1 mm on a 1M-triangle model); levels
  // that keep its topology (finer at the same count, so coarser ones qualify) are built
  // on a worker thread and taken up by a later render(). levels_pending: whether any
  // are still to be taken up; finish_levels waits for them and takes them up.
  bool levels_pending() const;
  void finish_levels();

  // Whether this EGL offers dmabuf import: camera frames may then come only as dmabufs
  // (VideoFrame::dmabuf); elsewhere a dmabuf frame must be mapped too, and is uploaded.
  bool dmabuf_import() const;
  // How the frames rendered so far reached the GPU: imported or uploaded.
  const VideoPathStats& video_path() const;
  // Drops the imported dmabufs: call when the camera frees or reallocates its buffers.
  void forget_dmabufs();

  // Draws one frame into the compositor's framebuffer. Fails on an input that does not
  // fit (a missing video or depth map the frame asks for, an unknown mesh).
  Status render(const Frame& frame);
  // Draws `objects` into the depth buffer alone (no colour, no light, no background):
  // for read_camera_z, an artificial depth map at a fraction of a frame's cost.
  Status render_depth(const std::vector<Instance>& objects);

  // Waits until the GPU has drawn everything asked of it (glFinish): when the frame has
  // left the renderer, for latency figures.
  void finish();
  // The frame as RGBA, row 0 at the top (GL's rows are bottom-up; this flips them).
  std::vector<std::uint8_t> read_rgba();
  // The depth buffer converted to camera Z in metres, row 0 at the top; 0 (no data)
  // where nothing was drawn, as in a DepthMap.
  std::vector<float> read_camera_z();

  // The image rectangle the virtual objects may cover: their projected bounding boxes'
  // union, grown by `margin_px` (the whole image when one reaches behind the near
  // plane; empty for none). What the light estimate leaves out.
  ImageRect footprint(const std::vector<Instance>& virtual_objects, int margin_px) const;

  ImageSize size() const { return size_; }
  // The GL framebuffer that holds the frame (for a display to present).
  unsigned framebuffer() const;
  const Mat4& projection() const { return projection_; }

  struct Gl;  // the GL objects, in the source file

 private:
  Compositor() = default;
  ImageSize size_;
  ClipRange clip_;
  Mat4 projection_ = Mat4::Identity();
  std::unique_ptr<Gl> gl_;
};

}  // namespace arkiosk::render
