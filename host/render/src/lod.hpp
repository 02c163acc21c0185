#pragma once
// Levels of detail for large glTF looks (meshoptimizer's simplifier), built when the
// mesh is added, and the choice of one per draw by the error it would show on screen.
// Private to host/render.
#include <cstdint>
#include <vector>

#include "arkiosk/render/gltf.hpp"

namespace arkiosk::render::detail {

struct LodLevel {
  std::vector<PbrPart> parts;  // index runs into the mesh's index buffer, one per part
  double error_m = 0.0;        // the simplifier's geometric error from the full mesh, metres: a bound (0 for it)
  std::size_t triangles = 0;
};

// Meshes with more triangles than this get levels of detail.
inline constexpr std::size_t kLodFromTriangles = 65536;

// Level 0 is the look's own parts; each next has about half the triangles of the one
// before, part by part: a part of up to 200,000 triangles is simplified from the level
// before with its topology kept (the errors add up, a bound); a larger one by the sloppy
// simplifier from the part's own triangles (its error is from the mesh itself; it may
// open UV seams on levels drawn only where their error is under a pixel). Until a level
// has under `floor` triangles or the simplifier stops gaining. The new levels' indices
// are appended to `indices`.
std::vector<LodLevel> build_lods(const Mesh& mesh, const PbrLook& look, std::vector<std::uint32_t>& indices,
                                 std::size_t floor = 2000);  // a shadow map draws a level of a few thousand

// The coarsest level whose error is at most `allowed_m`.
std::size_t choose_lod(const std::vector<LodLevel>& levels, double allowed_m);

}  // namespace arkiosk::render::detail
