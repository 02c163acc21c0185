#include "arkiosk/physics/point_set.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>

namespace arkiosk::physics {
namespace {

constexpr int kMaxDepth = 60;  // traversals keep a fixed stack; a median split halves each box

Status check_vertices(std::span<const Vec3f> vertices, const char* what) {
  if (vertices.empty()) {
    return fail(Errc::invalid_argument,
                std::string(what) + ": the object has no vertices; give at least one vertex in the object frame");
  }
  if (vertices.size() > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max())) {
    return fail(Errc::invalid_argument, std::string(what) + ": " + std::to_string(vertices.size()) +
                                            " vertices is more than a point set indexes (2^31 - 1)");
  }
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    if (!vertices[i].allFinite()) {
      return fail(Errc::invalid_argument, std::string(what) + ": vertex " + std::to_string(i) +
                                              " is not finite; every vertex must be a finite point in metres");
    }
  }
  return {};
}

struct Builder {
  std::vector<Vec3f>& points;
  std::vector<std::int32_t>& source;
  std::vector<BoxNode>& nodes;
  std::size_t leaf_size;
  int depth = 0;

  std::int32_t build(std::uint32_t begin, std::uint32_t end, int level) {
    depth = std::max(depth, level + 1);
    BoxNode node;
    node.begin = begin;
    node.end = end;
    node.min = points[begin];
    node.max = points[begin];
    for (std::uint32_t i = begin + 1; i < end; ++i) {
      node.min = node.min.cwiseMin(points[i]);
      node.max = node.max.cwiseMax(points[i]);
    }
    const auto index = static_cast<std::int32_t>(nodes.size());
    nodes.push_back(node);
    const Vec3f extent = node.max - node.min;
    if (end - begin <= leaf_size || level + 1 >= kMaxDepth || extent.maxCoeff() <= 0.0f) return index;
    int axis = 0;
    extent.maxCoeff(&axis);
    const std::uint32_t mid = begin + (end - begin) / 2;
    // Sort a permutation so the points and their source indices move together.
    std::vector<std::uint32_t> order(end - begin);
    std::iota(order.begin(), order.end(), begin);
    std::nth_element(order.begin(), order.begin() + (mid - begin), order.end(),
                     [&](std::uint32_t a, std::uint32_t b) { return points[a][axis] < points[b][axis]; });
    std::vector<Vec3f> p(order.size());
    std::vector<std::int32_t> s(order.size());
    for (std::size_t i = 0; i < order.size(); ++i) {
      p[i] = points[order[i]];
      s[i] = source[order[i]];
    }
    std::copy(p.begin(), p.end(), points.begin() + begin);
    std::copy(s.begin(), s.end(), source.begin() + begin);
    const std::int32_t left = build(begin, mid, level + 1);
    const std::int32_t right = build(mid, end, level + 1);
    nodes[static_cast<std::size_t>(index)].left = left;
    nodes[static_cast<std::size_t>(index)].right = right;
    return index;
  }
};

}  // namespace

Result<Bounds> bounds_of(std::span<const Vec3f> vertices) {
  if (auto ok = check_vertices(vertices, "bounds"); !ok) return tl::unexpected(ok.error());
  Bounds b{vertices[0], vertices[0]};
  for (const Vec3f& v : vertices) {
    b.min = b.min.cwiseMin(v);
    b.max = b.max.cwiseMax(v);
  }
  return b;
}

Result<PointSet> PointSet::bounding_box(std::span<const Vec3f> vertices) {
  auto b = bounds_of(vertices);
  if (!b) return tl::unexpected(b.error());
  return bounding_box(*b);
}

Result<PointSet> PointSet::bounding_box(const Bounds& bounds) {
  if (!bounds.min.allFinite() || !bounds.max.allFinite() || (bounds.max - bounds.min).minCoeff() < 0.0f) {
    return fail(Errc::invalid_argument,
                "bounding box: min must not exceed max and both must be finite (object frame, metres)");
  }
  PointSet set;
  set.kind_ = Kind::bounding_box;
  set.bounds_ = bounds;
  for (int i = 0; i < 8; ++i) {
    set.points_.push_back(bounds.corner(i));
    set.source_.push_back(-1);
  }
  return set;
}

Result<PointSet> PointSet::vertices(std::span<const Vec3f> vertices, std::size_t max_points) {
  auto b = bounds_of(vertices);
  if (!b) return tl::unexpected(b.error());
  PointSet set;
  set.kind_ = Kind::vertices;
  set.bounds_ = *b;
  if (max_points == 0 || max_points >= vertices.size()) {
    set.points_.assign(vertices.begin(), vertices.end());
    set.source_.resize(vertices.size());
    std::iota(set.source_.begin(), set.source_.end(), 0);
    return set;
  }
  // Farthest-point sampling, seeded with the vertices nearest to the box's 8 corners
  // (the extremes the paper's bounding-box test relies on).
  std::vector<float> d2(vertices.size(), std::numeric_limits<float>::infinity());
  set.points_.reserve(max_points);
  set.source_.reserve(max_points);
  auto take = [&](std::size_t index) {
    set.points_.push_back(vertices[index]);
    set.source_.push_back(static_cast<std::int32_t>(index));
    const Vec3f p = vertices[index];
    for (std::size_t i = 0; i < vertices.size(); ++i) d2[i] = std::min(d2[i], (vertices[i] - p).squaredNorm());
  };
  for (int c = 0; c < 8 && set.points_.size() < max_points; ++c) {
    const Vec3f corner = b->corner(c);
    std::size_t nearest = 0;
    float best = std::numeric_limits<float>::infinity();
    for (std::size_t i = 0; i < vertices.size(); ++i) {
      const float d = (vertices[i] - corner).squaredNorm();
      if (d < best) best = d, nearest = i;
    }
    if (d2[nearest] > 0.0f) take(nearest);  // not taken already
  }
  while (set.points_.size() < max_points) {
    std::size_t far = 0;
    float best = -1.0f;
    for (std::size_t i = 0; i < vertices.size(); ++i)
      if (d2[i] > best) best = d2[i], far = i;
    if (!(best > 0.0f)) break;  // every distinct vertex is in
    take(far);
  }
  return set;
}

Result<PointSet> PointSet::hierarchy(std::span<const Vec3f> vertices, std::size_t leaf_size) {
  auto b = bounds_of(vertices);
  if (!b) return tl::unexpected(b.error());
  if (leaf_size < 1 || leaf_size > 1024) {
    return fail(Errc::invalid_argument, "hierarchy: leaf size " + std::to_string(leaf_size) +
                                            " is out of range; give 1 to 1024 vertices per leaf (16 is usual)");
  }
  PointSet set;
  set.kind_ = Kind::hierarchy;
  set.bounds_ = *b;
  set.points_.assign(vertices.begin(), vertices.end());
  set.source_.resize(vertices.size());
  std::iota(set.source_.begin(), set.source_.end(), 0);
  Builder builder{set.points_, set.source_, set.nodes_, leaf_size};
  builder.build(0, static_cast<std::uint32_t>(vertices.size()), 0);
  set.depth_ = builder.depth;
  return set;
}

const char* to_string(PointSet::Kind kind) { return label_of(kind).data(); }  // the table's literals end in '\0'

}  // namespace arkiosk::physics
