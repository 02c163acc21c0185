#include "lod.hpp"

#include <meshoptimizer.h>

#include <algorithm>

namespace arkiosk::render::detail {
namespace {
constexpr std::size_t kSloppyFrom = 200000;
}  // namespace

std::vector<LodLevel> build_lods(const Mesh& mesh, const PbrLook& look, std::vector<std::uint32_t>& indices,
                                 std::size_t floor) {
  std::vector<LodLevel> levels(1);
  levels[0].parts = look.parts;
  levels[0].triangles = mesh.triangles();
  if (mesh.triangles() <= kLodFromTriangles || mesh.positions.empty()) return levels;
  const float* positions = mesh.positions[0].data();
  const std::size_t stride = sizeof(Eigen::Vector3f);
  static_assert(sizeof(Eigen::Vector3f) == 3 * sizeof(float));
  const double scale = meshopt_simplifyScale(positions, mesh.positions.size(), stride);
  std::vector<std::uint32_t> scratch;
  while (levels.back().triangles >= floor) {
    const LodLevel& previous = levels.back();
    LodLevel next;
    for (std::size_t k = 0; k < previous.parts.size(); ++k) {
      const PbrPart& part = previous.parts[k];
      const PbrPart& own = levels.front().parts[k];
      // Half the triangles, at any error: the levels are chosen by the error they reach.
      const std::size_t target = std::max<std::size_t>(part.index_count / 6 * 3, 3);
      scratch.resize(part.index_count);
      float error = 0.0f;
      std::size_t kept = 0;
      double error_m = previous.error_m;
      // Above kSloppyFrom triangles the sloppy simplifier (vertices merged on a grid,
      // several times faster) keeps a million-triangle load under two seconds. It starts
      // from the part's own triangles each time, so its error is from the mesh itself;
      // chained, its grid's errors would add up level on level.
      if (own.index_count >= 3 && own.index_count / 3 > kSloppyFrom) {
        kept = meshopt_simplifySloppy(scratch.data(), indices.data() + own.first_index, own.index_count, positions,
                                      mesh.positions.size(), stride, target, 1.0f, &error);
        error_m = static_cast<double>(error) * scale;
      } else if (part.index_count >= 3) {
        // Simplified from the level before, so the errors add up: a bound, not an estimate.
        kept = meshopt_simplify(scratch.data(), indices.data() + part.first_index, part.index_count, positions,
                                mesh.positions.size(), stride, target, 1.0f, 0, &error);
        error_m = previous.error_m + static_cast<double>(error) * scale;
      }
      next.error_m = std::max(next.error_m, error_m);
      next.parts.push_back({static_cast<std::uint32_t>(indices.size()), static_cast<std::uint32_t>(kept), part.material});
      indices.insert(indices.end(), scratch.begin(), scratch.begin() + static_cast<std::ptrdiff_t>(kept));
      next.triangles += kept / 3;
    }
    const bool gained = next.triangles < previous.triangles * 9 / 10;
    if (!gained) {
      indices.resize(next.parts.empty() ? indices.size() : next.parts.front().first_index);
      break;
    }
    levels.push_back(std::move(next));
  }
  return levels;
}

std::size_t choose_lod(const std::vector<LodLevel>& levels, double allowed_m) {
  std::size_t chosen = 0;
  for (std::size_t i = 1; i < levels.size(); ++i)
    if (levels[i].error_m <= allowed_m) chosen = i;
  return chosen;
}

}  // namespace arkiosk::render::detail
