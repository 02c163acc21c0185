#pragma once
// The points of a virtual object that collision tests check against the real world
// (paper, 6.1): its bounding-box vertices (the paper's choice), its mesh vertices (all,
// or decimated to N), or a hierarchy of boxes over the vertices, so that per-vertex
// tests run only where a box comes near a real surface.
//
// Points are in the object frame, float (the hot path projects millions per second).
// A PointSet is built once per object, never per sample.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "arkiosk/core/enum_names.hpp"
#include "arkiosk/core/error.hpp"

namespace arkiosk::physics {

using Vec3f = Eigen::Vector3f;

// An axis-aligned box in the object frame.
struct Bounds {
  Vec3f min = Vec3f::Zero();
  Vec3f max = Vec3f::Zero();

  Vec3f center() const { return 0.5f * (min + max); }
  Vec3f extent() const { return max - min; }
  float diagonal() const { return extent().norm(); }
  // Corner i: bit 0 picks x, bit 1 y, bit 2 z (0 = min, 1 = max).
  Vec3f corner(int i) const {
    return {(i & 1) ? max.x() : min.x(), (i & 2) ? max.y() : min.y(), (i & 4) ? max.z() : min.z()};
  }
};

// Fails on an empty span or a non-finite vertex (named by its index).
Result<Bounds> bounds_of(std::span<const Vec3f> vertices);

// One box of the hierarchy: it covers points()[begin, end). A leaf has left < 0.
struct BoxNode {
  Vec3f min;
  Vec3f max;
  std::uint32_t begin = 0;
  std::uint32_t end = 0;
  std::int32_t left = -1;
  std::int32_t right = -1;
  bool leaf() const { return left < 0; }
  std::uint32_t count() const { return end - begin; }
};

class PointSet {
 public:
  enum class Kind { bounding_box, vertices, hierarchy };

  // The 8 corners of the vertices' bounding box (the paper), or of a given box.
  static Result<PointSet> bounding_box(std::span<const Vec3f> vertices);
  static Result<PointSet> bounding_box(const Bounds& bounds);
  // The mesh vertices; with max_points > 0 and fewer than the mesh has, decimated to
  // max_points by farthest-point sampling, seeded with the vertices nearest to the 8
  // corners of the bounding box (spread over the surface, the extremes kept); fewer
  // when the mesh has fewer distinct vertices.
  static Result<PointSet> vertices(std::span<const Vec3f> vertices, std::size_t max_points = 0);
  // A binary tree of boxes over the vertices: each box split at the median of its
  // longest axis until a leaf holds at most leaf_size (1..1024) vertices. The points are
  // reordered so that every box covers a contiguous range.
  static Result<PointSet> hierarchy(std::span<const Vec3f> vertices, std::size_t leaf_size = 16);

  Kind kind() const { return kind_; }
  std::span<const Vec3f> points() const { return points_; }
  std::size_t size() const { return points_.size(); }
  const Bounds& bounds() const { return bounds_; }
  // The index in the input vertices of each point (bounding box: -1, a corner).
  std::span<const std::int32_t> source_index() const { return source_; }
  // Hierarchy only (empty otherwise): node 0 is the root.
  std::span<const BoxNode> nodes() const { return nodes_; }
  // The tree's depth (0 when there are no nodes); traversals keep a stack this deep.
  int depth() const { return depth_; }

 private:
  PointSet() = default;
  Kind kind_ = Kind::vertices;
  std::vector<Vec3f> points_;
  std::vector<std::int32_t> source_;
  std::vector<BoxNode> nodes_;
  Bounds bounds_;
  int depth_ = 0;
};

// The configuration's and the command line's names (physics.points, drop --points).
inline constexpr EnumName<PointSet::Kind> kPointSetKindNames[] = {
    {PointSet::Kind::bounding_box, "bbox", "bounding box"},
    {PointSet::Kind::vertices, "vertices", "vertices"},
    {PointSet::Kind::hierarchy, "hierarchy", "hierarchy"},
};
constexpr std::span<const EnumName<PointSet::Kind>> enum_names(PointSet::Kind) { return kPointSetKindNames; }

const char* to_string(PointSet::Kind kind);

}  // namespace arkiosk::physics
