#include "lod.hpp"

#include <meshoptimizer.h>

#include <algorithm>

namespace arkiosk::render::detail {
namespace {
constexpr std::size_t kSloppyFrom = 200000;
// Whether LodBuild::fast simplifies this part (its own triangles) with the sloppy simplifier.
bool sloppy_when_fast(const PbrPart& own) { return own.index_count / 3 > kSloppyFrom; }
}  // namespace

bool fast_build_is_sloppy(const std::vector<PbrPart>& parts) {
  return std::any_of(parts.begin(), parts.end(), sloppy_when_fast);
}

std::vector<LodLevel> build_lods(const Mesh& mesh, const std::vector<PbrPart>& parts, std::vector<std::uint32_t>& indices,
                                 LodBuild how, const std::atomic<bool>* stop, std::size_t floor) {
  std::vector<LodLevel> levels(1);
  levels[0].parts = parts;
  levels[0].triangles = mesh.triangles();
  if (mesh.triangles() <= kLodFromTriangles || mesh.positions.empty()) return levels;
  const float* positions = mesh.positions[0].data();
  const std::size_t stride = sizeof(Eigen::Vector3f);
  static_assert(sizeof(Eigen::Vector3f) == 3 * sizeof(float));
  const double scale = meshopt_simplifyScale(positions, mesh.positions.size(), stride);
  std::vector<std::uint32_t> scratch;
  // Each part's error so far: a part's level adds its own step's error to its own, not
  // to the worst part's.
  std::vector<double> part_error_m(parts.size(), 0.0);
  while (levels.back().triangles >= floor && !(stop && stop->load())) {
    const LodLevel& previous = levels.back();
    LodLevel next;
    std::vector<double> next_error_m = part_error_m;
    for (std::size_t k = 0; k < previous.parts.size(); ++k) {
      const PbrPart& part = previous.parts[k];
      const PbrPart& own = levels.front().parts[k];
      // Half the triangles, at any error: the levels are chosen by the error they reach.
      const std::size_t target = std::max<std::size_t>(part.index_count / 6 * 3, 3);
      scratch.resize(std::max(part.index_count, own.index_count));  // the simplifiers' worst case: their input
      float error = 0.0f;
      std::size_t kept = 0;
      if (part.index_count < 3) {
        // Nothing left of this part.
      } else if (how == LodBuild::fast && sloppy_when_fast(own)) {
        // Above kSloppyFrom triangles the sloppy simplifier (vertices merged on a grid,
        // several times faster) keeps a million-triangle load under two seconds. It
        // starts from the part's own triangles each time, so its error is from the mesh
        // itself; chained, its grid's errors would add up level on level.
        kept = meshopt_simplifySloppy(scratch.data(), indices.data() + own.first_index, own.index_count, positions,
                                      mesh.positions.size(), stride, target, 1.0f, &error);
        next_error_m[k] = static_cast<double>(error) * scale;
      } else {
        // Simplified from the level before, so the errors add up: a bound, not an estimate.
        kept = meshopt_simplify(scratch.data(), indices.data() + part.first_index, part.index_count, positions,
                                mesh.positions.size(), stride, target, 1.0f, 0, &error);
        next_error_m[k] = part_error_m[k] + static_cast<double>(error) * scale;
      }
      next.error_m = std::max(next.error_m, next_error_m[k]);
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
    part_error_m = std::move(next_error_m);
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
