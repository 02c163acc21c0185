#pragma once
// Analytic real worlds for the physics tests and bench: planes and boxes at known poses
// in the camera frame, their depth maps by ray intersection at each pixel centre, and a
// box object (its corners, or a grid of vertices over its surface).
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "arkiosk/core/camera.hpp"
#include "arkiosk/core/depth.hpp"
#include "arkiosk/core/transform.hpp"
#include "arkiosk/physics/point_set.hpp"

namespace arkiosk::physics::test {

// n . p = offset, camera frame; the camera (the origin) on the side where n . p < offset.
struct Plane {
  Vec3 n;
  double offset;
  // Z of the plane along the unit-z ray (x/z, y/z, 1); 0 (no data) where it misses.
  double z_along(const Vec3& ray) const {
    const double nd = n.dot(ray);
    return nd > 1e-12 ? offset / nd : 0.0;
  }
  double signed_distance(const Vec3& p) const { return n.dot(p) - offset; }  // > 0: beyond
};

// An oriented box: T_camera_box and its half extents.
struct Solid {
  Transform T_camera_box = Transform::Identity();
  Vec3 half = Vec3::Ones();
  // Z of the first hit along the unit-z ray, 0 when the ray misses (slab method).
  double z_along(const Vec3& ray) const {
    const Transform T_box_camera = T_camera_box.inverse();
    const Vec3 o = T_box_camera.translation();
    const Vec3 d = T_box_camera.linear() * ray;
    double t0 = 0.0, t1 = std::numeric_limits<double>::infinity();
    for (int a = 0; a < 3; ++a) {
      if (std::abs(d[a]) < 1e-15) {
        if (std::abs(o[a]) > half[a]) return 0.0;
        continue;
      }
      double ta = (-half[a] - o[a]) / d[a], tb = (half[a] - o[a]) / d[a];
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
      if (t0 > t1) return 0.0;
    }
    return t0 > 0.0 ? t0 : 0.0;  // Z = t, the ray's z being 1
  }
};

inline Vec3 ray(const Intrinsics& k, double u, double v) { return {(u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0}; }

// The nearest hit of any plane or box at every pixel centre.
inline DepthMap render(const Intrinsics& k, ImageSize size, const std::vector<Plane>& planes,
                       const std::vector<Solid>& solids) {
  DepthMap m{size, std::vector<float>(static_cast<std::size_t>(size.width) * size.height, 0.0f)};
  for (int r = 0; r < size.height; ++r) {
    for (int c = 0; c < size.width; ++c) {
      const Vec3 d = ray(k, c, r);
      double z = 0.0;
      for (const Plane& p : planes) {
        const double h = p.z_along(d);
        if (h > 0.0 && (z == 0.0 || h < z)) z = h;
      }
      for (const Solid& s : solids) {
        const double h = s.z_along(d);
        if (h > 0.0 && (z == 0.0 || h < z)) z = h;
      }
      m.z_m[static_cast<std::size_t>(r) * size.width + c] = static_cast<float>(z);
    }
  }
  return m;
}

// A box of the given full size centred on the object origin: its surface as a grid of
// n x n cells per face ((n+1)^3 - (n-1)^3 distinct vertices).
inline std::vector<Vec3f> box_vertices(const Vec3& size, int n) {
  std::vector<Vec3f> v;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j)
      for (int k = 0; k <= n; ++k) {
        if (i != 0 && i != n && j != 0 && j != n && k != 0 && k != n) continue;
        const Vec3 p(size.x() * (static_cast<double>(i) / n - 0.5), size.y() * (static_cast<double>(j) / n - 0.5),
                     size.z() * (static_cast<double>(k) / n - 0.5));
        v.push_back(p.cast<float>());
      }
  return v;
}

inline Transform pose(const Vec3& rotvec, const Vec3& t) { return make_transform(rotation_from_rotvec(rotvec), t); }

constexpr double deg(double d) { return d * M_PI / 180.0; }

// How far the depth stored at p's nearest pixel can differ from the surface's depth on
// p's own ray: the spread of the surface depth over the pixel square around p.
template <class Surface>
double pixel_depth_spread(const Intrinsics& k, const Surface& s, const Vec3& p) {
  const double u = k.cx + k.fx * p.x() / p.z(), v = k.cy + k.fy * p.y() / p.z();
  const double z0 = s.z_along(ray(k, u, v));
  double spread = 0.0;
  for (double du : {-0.5, 0.5})
    for (double dv : {-0.5, 0.5}) spread = std::max(spread, std::abs(s.z_along(ray(k, u + du, v + dv)) - z0));
  return spread;
}

}  // namespace arkiosk::physics::test
