#pragma once
// Levels of detail for large glTF looks (meshoptimizer's simplifier), built when the
// mesh is added, and the choice of one per draw by the error it would show on screen.
// Private to host/render.
#include <atomic>
#include <cstdint>
#include <vector>

#include "arkiosk/render/gltf.hpp"

namespace arkiosk::render::detail {

struct LodLevel {
  std::vector<PbrPart> parts;  // index runs into the mesh's index buffer, one per part
  double error_m = 0.0;        // the simplifier's geometric error from the full mesh, metres, its worst part's (0 for it):
                               // a bound where topology is kept, the grid's estimate where sloppy
  std::size_t triangles = 0;
};

// Meshes with more triangles than this get levels of detail.
inline constexpr std::size_t kLodFromTriangles = 65536;

// fast: a part of over 200,000 triangles by the sloppy simplifier (vertices merged on a
// grid: a million-triangle load stays under two seconds, but its error is about the
// grid's cell); keep_topology: every part by the simplifier that keeps its topology
// (finer levels at the same count; seconds for a million triangles, so built on a
// worker after the load, Compositor::levels_pending).
enum class LodBuild { fast, keep_topology };

// Level 0 is the parts themselves; each next has about half the triangles of the one
// before, part by part: simplified from the level before with its topology kept (the
// errors add up, a bound), or by the sloppy simplifier from the part's own triangles
// (its error is from the mesh itself; it may open UV seams on levels drawn only where
// their error is under a pixel). Until a level has under `floor` triangles, the
// simplifier stops gaining, or `stop` is set (between levels). The new levels' indices
// are appended to `indices`.
std::vector<LodLevel> build_lods(const Mesh& mesh, const std::vector<PbrPart>& parts, std::vector<std::uint32_t>& indices,
                                 LodBuild how = LodBuild::fast, const std::atomic<bool>* stop = nullptr,
                                 std::size_t floor = 2000);  // a shadow map draws a level of a few thousand
// Whether LodBuild::fast would use the sloppy simplifier for one of `parts`, so that
// keep_topology levels are worth building.
bool fast_build_is_sloppy(const std::vector<PbrPart>& parts);

// The coarsest level whose error is at most `allowed_m`.
std::size_t choose_lod(const std::vector<LodLevel>& levels, double allowed_m);

}  // namespace arkiosk::render::detail
