#pragma once
// The GPU side of glTF's PBR looks (pbr.cpp): a look's attributes and textures beside a
// GpuMesh, the small environment the ambient light comes from, and the draw of the
// virtual objects that have a look. Private to host/render.
#include <GLES3/gl3.h>

#include <array>
#include <vector>

#include "arkiosk/render/gltf.hpp"
#include "lod.hpp"

namespace arkiosk::render {
struct GpuMesh;
struct Instance;
}

namespace arkiosk::render::detail {

struct Pass;

struct GpuLook {
  GLuint attributes = 0;        // uv (2) and colour (4), interleaved, attributes 2 and 3
  std::vector<GLuint> textures;  // one per PbrLook::textures
  std::vector<LodLevel> levels;  // [0]: the look's own parts; then coarser (lod.hpp)
  std::vector<PbrMaterial> materials;
  bool any_blend = false;
};

// An environment cube (radiance, +Z up) with mips prefiltered by roughness, and its
// irradiance as order-2 spherical harmonics divided by pi.
struct Environment {
  GLuint cube = 0;
  int levels = 1;
  std::array<Eigen::Vector3f, 9> sh{};
};

// A room as the environment: a bright ceiling with a light panel, pale walls, a darker
// floor. Its maps are computed on the CPU once per process; each compositor uploads them
// on the first frame that draws a look.
Environment make_environment();
void destroy(Environment& e);

// Uploads `look` for the mesh whose VAO is `vao`: its attributes into the VAO, its
// textures (base colour and emissive as sRGB) with mips; `levels` index the VAO's
// element buffer.
GpuLook upload_look(GLuint vao, const PbrLook& look, std::vector<LodLevel> levels);
void destroy(GpuLook& look);

// Draws the virtual objects whose mesh has a look, opaque and masked parts first, then
// the blended ones over them without writing depth. `soft` as for lit.frag.
void draw_looks(const Pass& p, GLuint program, bool soft);

// The level of a look to draw where an error of `allowed_m` cannot be seen (none: every
// level of a mesh without a look is its whole index buffer).
const LodLevel* level_for(const GpuMesh& m, double allowed_m);
// The allowed error for an instance on screen: a pixel's size at its nearest point.
double pixel_error_m(const Pass& p, const Instance& instance);

}  // namespace arkiosk::render::detail
