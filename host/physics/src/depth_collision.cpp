#include "arkiosk/physics/depth_collision.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <string>

namespace arkiosk::physics {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kEdge = 0.01f;  // px: a box counts as inside or off the image only this clearly
constexpr float kSign[2] = {-1.0f, 1.0f};

// The pose as float rows, for the hot loop.
struct PoseF {
  float r[9];
  float t[3];
  explicit PoseF(const Transform& T) {
    const Mat3 R = T.linear();
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) r[3 * i + j] = static_cast<float>(R(i, j));
      t[i] = static_cast<float>(T.translation()[i]);
    }
  }
  void apply(const Vec3f& p, float& x, float& y, float& z) const {
    x = r[0] * p.x() + r[1] * p.y() + r[2] * p.z() + t[0];
    y = r[3] * p.x() + r[4] * p.y() + r[5] * p.z() + t[1];
    z = r[6] * p.x() + r[7] * p.y() + r[8] * p.z() + t[2];
  }
};

struct Tally {
  CollisionResult r;
  std::span<std::uint32_t> out;
  float tolerance;
  bool out_collides;

  void mark_behind(std::uint32_t index) {
    ++r.behind;
    if (r.written < out.size()) out[r.written++] = index;
  }
  void outside(std::uint32_t index) {
    ++r.outside;
    if (out_collides) {
      ++r.tested;
      mark_behind(index);
    }
  }
  void depth(std::uint32_t index, float z, float d) {
    if (!(d > 0.0f)) {
      ++r.no_data;
      return;
    }
    ++r.tested;
    const float e = z - d;
    if (e > r.deepest_m) {
      r.deepest_m = e;
      r.deepest_index = static_cast<std::int32_t>(index);
    }
    if (e > tolerance) mark_behind(index);
  }
};

}  // namespace

// Reaches into the collider's pyramid for the traversal below.
struct ColliderAccess {
  const DepthCollider& c;

  // Over the inclusive pixel rectangle: the least depth among pixels with data (+inf
  // when none has), whether any pixel has data, and whether all have.
  void footprint(int c0, int c1, int r0, int r1, float& min_z, bool& any_data, bool& all_data) const {
    // The coarsest level needed is about log2 of the span; step up from one below it.
    const int top = static_cast<int>(c.levels_.size()) - 1;
    const int span = std::max(c1 - c0, r1 - r0);
    int level = std::max(0, std::min(top, static_cast<int>(std::bit_width(static_cast<unsigned>(span))) - 1));
    while (level < top && (((c1 >> level) - (c0 >> level)) > 1 || ((r1 >> level) - (r0 >> level)) > 1)) ++level;
    const auto& L = c.levels_[static_cast<std::size_t>(level)];
    min_z = kInf;
    std::uint8_t any = 0, all = 2;
    for (int r = r0 >> level; r <= (r1 >> level); ++r) {
      for (int q = c0 >> level; q <= (c1 >> level); ++q) {
        const std::size_t i = static_cast<std::size_t>(r) * L.width + q;
        min_z = std::min(min_z, L.min_z[i]);
        any = static_cast<std::uint8_t>(any | L.flags[i]);
        all = static_cast<std::uint8_t>(all & L.flags[i]);
      }
    }
    any_data = (any & 1) != 0;
    all_data = (all & 2) != 0;
  }

  // The pinhole path: per-vertex tests over [begin, end).
  void vertices(const PointSet& set, const PoseF& T, std::uint32_t begin, std::uint32_t end, Tally& tally) const {
    const Intrinsics& k = c.camera_.intrinsics();
    const float fx = static_cast<float>(k.fx), fy = static_cast<float>(k.fy);
    const float cx = static_cast<float>(k.cx), cy = static_cast<float>(k.cy);
    const float umax = static_cast<float>(c.width_) - 0.5f, vmax = static_cast<float>(c.height_) - 0.5f;
    const float* z_map = c.z_.data();
    const std::size_t w = static_cast<std::size_t>(c.width_);
    const Vec3f* p = set.points().data();
    tally.r.evaluated += end - begin;
    for (std::uint32_t i = begin; i < end; ++i) {
      float x, y, z;
      T.apply(p[i], x, y, z);
      if (!(z > 0.0f)) {
        tally.outside(i);
        continue;
      }
      const float inv = 1.0f / z;
      const float u = cx + fx * x * inv;
      const float v = cy + fy * y * inv;
      if (!(u >= -0.5f && u < umax && v >= -0.5f && v < vmax)) {
        tally.outside(i);
        continue;
      }
      const auto col = static_cast<std::size_t>(u + 0.5f);
      const auto row = static_cast<std::size_t>(v + 0.5f);
      tally.depth(i, z, z_map[row * w + col]);
    }
  }

  // Any camera model: through CameraModel::project, in double.
  void vertices_distorted(const PointSet& set, const Transform& T, Tally& tally) const {
    const auto pts = set.points();
    tally.r.evaluated += static_cast<std::uint32_t>(pts.size());
    for (std::uint32_t i = 0; i < pts.size(); ++i) {
      const Vec3 pc = T * pts[i].cast<double>();
      const auto px = c.camera_.project(pc);
      if (!px || !c.camera_.contains(*px)) {
        tally.outside(i);
        continue;
      }
      const auto col = static_cast<int>(std::floor(px->x() + 0.5));
      const auto row = static_cast<int>(std::floor(px->y() + 0.5));
      tally.depth(i, static_cast<float>(pc.z()), c.depth_at(col, row));
    }
  }

  void tree(const PointSet& set, const PoseF& T, float margin, bool exact, Tally& tally) const {
    const auto nodes = set.nodes();
    const Intrinsics& k = c.camera_.intrinsics();
    const float fx = static_cast<float>(k.fx), fy = static_cast<float>(k.fy);
    const float cx = static_cast<float>(k.cx), cy = static_cast<float>(k.cy);
    const float wf = static_cast<float>(c.width_), hf = static_cast<float>(c.height_);
    std::array<std::int32_t, 64> stack;
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const BoxNode& node = nodes[static_cast<std::size_t>(stack[--top])];
      ++tally.r.boxes;
      // The box in the camera frame: its centre and half axes, then its corners.
      const Vec3f mid = 0.5f * (node.min + node.max), half = 0.5f * (node.max - node.min);
      float m[3];
      T.apply(mid, m[0], m[1], m[2]);
      float ax[3][3];
      for (int a = 0; a < 3; ++a)
        for (int r = 0; r < 3; ++r) ax[a][r] = T.r[3 * r + a] * half[a];
      const float zspan = std::abs(ax[0][2]) + std::abs(ax[1][2]) + std::abs(ax[2][2]);
      const float zmin = m[2] - zspan, zmax = m[2] + zspan;
      bool settled = false;
      if (!(zmax > 0.0f)) {  // wholly behind the camera
        for (std::uint32_t i = node.begin; i < node.end; ++i) tally.outside(i);
        settled = true;
      } else if (zmin > 0.0f) {
        // Written over arrays of 8 so that the compiler can use vector lanes.
        alignas(32) float u8[8], v8[8];
        for (int i = 0; i < 8; ++i) {
          const float sx = kSign[i & 1], sy = kSign[(i >> 1) & 1], sz = kSign[(i >> 2) & 1];
          const float x = m[0] + sx * ax[0][0] + sy * ax[1][0] + sz * ax[2][0];
          const float y = m[1] + sx * ax[0][1] + sy * ax[1][1] + sz * ax[2][1];
          const float z = m[2] + sx * ax[0][2] + sy * ax[1][2] + sz * ax[2][2];
          const float inv = 1.0f / z;
          u8[i] = cx + fx * x * inv;
          v8[i] = cy + fy * y * inv;
        }
        float umin = u8[0], umax = u8[0], vmin = v8[0], vmax = v8[0];
        for (int i = 1; i < 8; ++i) {
          umin = std::min(umin, u8[i]), umax = std::max(umax, u8[i]);
          vmin = std::min(vmin, v8[i]), vmax = std::max(vmax, v8[i]);
        }
        if (umax < -0.5f - kEdge || umin >= wf - 0.5f + kEdge || vmax < -0.5f - kEdge || vmin >= hf - 0.5f + kEdge) {
          for (std::uint32_t i = node.begin; i < node.end; ++i) tally.outside(i);
          settled = true;
        } else if (umin >= -0.5f + kEdge && umax < wf - 0.5f - kEdge && vmin >= -0.5f + kEdge &&
                   vmax < hf - 0.5f - kEdge) {
          const int c0 = std::max(0, static_cast<int>(umin + 0.5f - kEdge));
          const int c1 = std::min(c.width_ - 1, static_cast<int>(umax + 0.5f + kEdge));
          const int r0 = std::max(0, static_cast<int>(vmin + 0.5f - kEdge));
          const int r1 = std::min(c.height_ - 1, static_cast<int>(vmax + 0.5f + kEdge));
          float min_z;
          bool any_data, all_data;
          footprint(c0, c1, r0, r1, min_z, any_data, all_data);
          if (!any_data) {
            tally.r.no_data += node.count();
            settled = true;
          } else if ((all_data || !exact) && zmax * (1.0f + 1e-6f) <= min_z + tally.tolerance - margin) {
            tally.r.tested += node.count();
            settled = true;
          }
        }
      }
      if (settled) continue;
      if (node.leaf()) {
        vertices(set, T, node.begin, node.end, tally);
      } else {
        stack[top++] = node.right;
        stack[top++] = node.left;
      }
    }
  }
};

Status check_options(const DepthCollisionOptions& o) {
  if (!std::isfinite(o.tolerance_m) || o.tolerance_m < 0.0) {
    return fail(Errc::invalid_argument, "collision tolerance " + std::to_string(o.tolerance_m) +
                                            " m must be finite and >= 0 (DepthLab uses 0.15 m)");
  }
  if (!(o.vote_fraction >= 0.0 && o.vote_fraction < 1.0)) {
    return fail(Errc::invalid_argument, "collision vote fraction " + std::to_string(o.vote_fraction) +
                                            " must be in [0, 1): 0 means any single point, DepthLab uses 0.2");
  }
  if (!std::isfinite(o.near_margin_m) || o.near_margin_m < 0.0) {
    return fail(Errc::invalid_argument,
                "collision near margin " + std::to_string(o.near_margin_m) + " m must be finite and >= 0");
  }
  return {};
}

Status check_options(const SweepOptions& o) {
  if (!(o.step_px > 0.0) || !std::isfinite(o.step_px)) {
    return fail(Errc::invalid_argument,
                "sweep step " + std::to_string(o.step_px) + " px must be positive and finite (1 px is usual)");
  }
  if (!(o.min_fraction_step > 0.0 && o.min_fraction_step <= 1.0)) {
    return fail(Errc::invalid_argument, "sweep minimum fraction step " + std::to_string(o.min_fraction_step) +
                                            " must be in (0, 1]");
  }
  return {};
}

Result<DepthCollider> DepthCollider::create(const Intrinsics& intrinsics, const DepthMap& depth) {
  auto camera = CameraModel::create(intrinsics, depth.size);
  if (!camera) {
    return fail(camera.error().code, "depth collider: " + camera.error().message);
  }
  DepthCollider collider(*camera);
  if (auto ok = collider.update(depth); !ok) return tl::unexpected(ok.error());
  return collider;
}

Status DepthCollider::update(const DepthMap& depth) {
  const ImageSize s = depth.size;
  if (s.width <= 0 || s.height <= 0 ||
      depth.z_m.size() != static_cast<std::size_t>(s.width) * static_cast<std::size_t>(s.height)) {
    return fail(Errc::invalid_argument, "depth collider: the depth map holds " + std::to_string(depth.z_m.size()) +
                                            " values for " + std::to_string(s.width) + "x" +
                                            std::to_string(s.height) + "; it needs width x height > 0");
  }
  if (s.width != width_ || s.height != height_) {
    auto camera = CameraModel::create(camera_.intrinsics(), s);
    if (!camera) return fail(camera.error().code, "depth collider: " + camera.error().message);
    camera_ = *camera;
    width_ = s.width;
    height_ = s.height;
    levels_.clear();
    int w = width_, h = height_;
    for (;;) {
      Level L;
      L.width = w;
      L.height = h;
      L.min_z.resize(static_cast<std::size_t>(w) * h);
      L.flags.resize(static_cast<std::size_t>(w) * h);
      levels_.push_back(std::move(L));
      if (w == 1 && h == 1) break;
      w = (w + 1) / 2;
      h = (h + 1) / 2;
    }
  }
  z_.resize(depth.z_m.size());
  for (std::size_t i = 0; i < z_.size(); ++i) {
    const float d = depth.z_m[i];
    z_[i] = (d > 0.0f && d < kInf) ? d : 0.0f;  // NaN, 0, negative, infinite: no data
  }
  rebuild();
  return {};
}

void DepthCollider::rebuild() {
  Level& base = levels_[0];
  const Intrinsics& k = camera_.intrinsics();
  double xmin = kInf, ymin = kInf, zmin = kInf, xmax = -kInf, ymax = -kInf, zmax = -kInf;
  for (int r = 0; r < height_; ++r) {
    const double yn = (r - k.cy) / k.fy;
    double row_min_x = kInf, row_max_x = -kInf, row_min_z = kInf, row_max_z = -kInf;
    for (int q = 0; q < width_; ++q) {
      const std::size_t i = static_cast<std::size_t>(r) * width_ + q;
      const float d = z_[i];
      const bool has = d > 0.0f;
      base.min_z[i] = has ? d : kInf;
      base.flags[i] = has ? 3 : 0;
      if (has) {
        const double x = (q - k.cx) / k.fx * d;
        row_min_x = std::min(row_min_x, x), row_max_x = std::max(row_max_x, x);
        row_min_z = std::min(row_min_z, static_cast<double>(d)), row_max_z = std::max(row_max_z, static_cast<double>(d));
      }
    }
    if (row_max_z >= row_min_z) {
      xmin = std::min(xmin, row_min_x), xmax = std::max(xmax, row_max_x);
      zmin = std::min(zmin, row_min_z), zmax = std::max(zmax, row_max_z);
      ymin = std::min({ymin, yn * row_min_z, yn * row_max_z});
      ymax = std::max({ymax, yn * row_min_z, yn * row_max_z});
    }
  }
  has_data_ = zmax >= zmin;
  data_min_ = has_data_ ? Vec3(xmin, ymin, zmin) : Vec3::Zero();
  data_max_ = has_data_ ? Vec3(xmax, ymax, zmax) : Vec3::Zero();
  for (std::size_t l = 1; l < levels_.size(); ++l) {
    const Level& fine = levels_[l - 1];
    Level& coarse = levels_[l];
    for (int r = 0; r < coarse.height; ++r) {
      for (int q = 0; q < coarse.width; ++q) {
        float m = kInf;
        std::uint8_t any = 0, all = 2;
        for (int dr = 0; dr < 2; ++dr) {
          const int fr = 2 * r + dr;
          if (fr >= fine.height) break;
          for (int dq = 0; dq < 2; ++dq) {
            const int fq = 2 * q + dq;
            if (fq >= fine.width) break;
            const std::size_t i = static_cast<std::size_t>(fr) * fine.width + fq;
            m = std::min(m, fine.min_z[i]);
            any = static_cast<std::uint8_t>(any | (fine.flags[i] & 1));
            all = static_cast<std::uint8_t>(all & fine.flags[i]);
          }
        }
        const std::size_t o = static_cast<std::size_t>(r) * coarse.width + q;
        coarse.min_z[o] = m;
        coarse.flags[o] = static_cast<std::uint8_t>(any | all);
      }
    }
  }
}

CollisionResult DepthCollider::test(const PointSet& points, const Transform& T_camera_object,
                                    const DepthCollisionOptions& options, std::span<std::uint32_t> behind_out) const {
  Tally tally{{}, behind_out, static_cast<float>(options.tolerance_m), options.out_of_view == OutOfView::collides};
  const ColliderAccess access{*this};
  if (!camera_.intrinsics().distortion.is_zero()) {
    access.vertices_distorted(points, T_camera_object, tally);
  } else {
    const PoseF T(T_camera_object);
    if (points.kind() == PointSet::Kind::hierarchy && !points.nodes().empty()) {
      access.tree(points, T, static_cast<float>(options.near_margin_m), options.exact_counts, tally);
    } else {
      access.vertices(points, T, 0, static_cast<std::uint32_t>(points.size()), tally);
    }
  }
  CollisionResult& r = tally.r;
  r.collides = r.behind > 0 && static_cast<double>(r.behind) > options.vote_fraction * static_cast<double>(r.tested);
  return r;
}

}  // namespace arkiosk::physics
