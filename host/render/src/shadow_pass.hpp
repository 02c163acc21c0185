#pragma once
// The virtual objects' shadows on the real world (compositor.hpp's Shadows): where the
// light's frame is, the shadow map, and the pass that darkens the real surfaces that
// receive them. Private to host/render; Compositor::render runs them between the real
// world and the virtual objects.
#include <vector>

#include "compositor_gl.hpp"

namespace arkiosk::render::detail {

// The light's frame fitted to the virtual objects: x, y across the beam, z along it
// (the direction the light travels), the objects' extent in x and y (grown by the
// penumbra) and their nearest z.
struct ShadowSpace {
  Eigen::Matrix4f light_from_camera = Eigen::Matrix4f::Identity();
  float x0 = 0, y0 = 0, width = 0, height = 0, z0 = 0, z1 = 0;
  bool empty = true;
};

ShadowSpace shadow_space(const Pass& p);
// The window rectangle the frame's shadows may fall in, where the real world must be
// drawn too: the objects' extent swept along the light for Shadows::reach_m (the whole
// frame if that reaches behind the camera); empty when the frame has none (shadows off,
// no occlusion, no virtual object, or a luma key or depth view, which cannot show them).
Rect shadow_region(const Pass& p);
// Both passes below within `region` (shadow_region's), from the poses the objects are
// drawn at: the late ones (Frame::before_virtual) when they moved.
void shadow_passes(const Pass& p, const Rect& region, bool model, bool soft);

// Creates the two shadow maps (DEPTH24 textures sampled with comparison) and their
// framebuffers at `size` texels a side, the receivers' outline buffer, and the shadows'
// alpha mask at half of `frame` a side.
Status make_shadow_target(Compositor::Gl& gl, int size, ImageSize frame);
// Draws the virtual objects' distance along the light into the shadow map, and (model:
// the registered models are known) the real models' into the real one, so that a
// surface the real world already shades (the floor under a table) gets no second shadow.
void shadow_map_pass(const Pass& p, const ShadowSpace& s, bool model);
// Darkens what receives a shadow within `region`: the real surface from the depth buffer
// (model, hard edges) or a camera-Z texture (model soft: real_z; depth: the depth map).
// `triangles` (window coordinates, x y per vertex) cover the receivers within `region`:
// the swept box's outline, or (depth-based) the tiles whose depth-map surface meets the box.
// The shadows are found at every other pixel a side (the mask; a quarter of the work,
// the dearest pass on a software rasteriser) and blended at full size, interpolated:
// a shadow's edge is soft over several pixels. A pixel beside a shadowed one at a
// depth break (or one with no depth data) gets their blend: a one-pixel fringe.
void shadow_receive_pass(const Pass& p, const ShadowSpace& s, const Rect& region, const std::vector<float>& triangles,
                         bool model, bool soft);

}  // namespace arkiosk::render::detail
