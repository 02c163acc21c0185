// Motion against the depth map: the swept test between two poses, bisection to the
// contact, and the real-time loop's constrained step (physics/depth_collision.hpp).
#include <algorithm>
#include <cmath>

#include "arkiosk/physics/depth_collision.hpp"

namespace arkiosk::physics {
namespace {

Vec3 corner_d(const Bounds& b, int i) { return b.corner(i).cast<double>(); }

// Where in the image a camera-frame point lands (pinhole), empty behind the camera.
bool pinhole(const Intrinsics& k, const Vec3& p, Vec2& px) {
  if (!(p.z() > 1e-9)) return false;
  px = Vec2(k.cx + k.fx * p.x() / p.z(), k.cy + k.fy * p.y() / p.z());
  return true;
}

}  // namespace

double pixel_rate(const Intrinsics& k, const Bounds& bounds, const Transform& T_a, const Transform& T_b, double s) {
  const Transform T = interpolate(T_a, T_b, s);
  const Vec3 omega = rotvec_from_rotation(T_b.linear() * T_a.linear().transpose());
  const Vec3 dt = T_b.translation() - T_a.translation();
  double rate = 0.0;
  for (int i = 0; i < 8; ++i) {
    const Vec3 rp = T.linear() * corner_d(bounds, i);
    const Vec3 p = rp + T.translation();
    if (!(p.z() > 1e-9)) continue;
    const Vec3 v = omega.cross(rp) + dt;
    const double du = k.fx * (v.x() / p.z() - p.x() * v.z() / (p.z() * p.z()));
    const double dv = k.fy * (v.y() / p.z() - p.y() * v.z() / (p.z() * p.z()));
    rate = std::max(rate, std::hypot(du, dv));
  }
  return rate;
}

SweepResult sweep(const DepthCollider& collider, const PointSet& points, const Transform& T_from,
                  const Transform& T_to, const DepthCollisionOptions& options, const SweepOptions& so) {
  SweepResult out;
  const Intrinsics& k = collider.intrinsics();
  double s = 0.0;
  while (s < 1.0) {
    double rate = pixel_rate(k, points.bounds(), T_from, T_to, s);
    double ds = rate > 0.0 ? so.step_px / rate : 1.0;
    // The image motion speeds up as the object nears the camera: take the faster end.
    const double ahead = pixel_rate(k, points.bounds(), T_from, T_to, std::min(1.0, s + ds));
    if (ahead > rate) ds = so.step_px / ahead;
    ds = std::max(ds, so.min_fraction_step);
    const double next = std::min(1.0, s + ds);
    out.at_hit = collider.test(points, interpolate(T_from, T_to, next), options);
    ++out.samples;
    if (out.at_hit.collides) {
      out.collides = true;
      out.fraction = next;
      out.last_free = s;
      return out;
    }
    s = next;
  }
  out.fraction = 1.0;
  out.last_free = 1.0;
  return out;
}

namespace {

// Bisects the path from T_free (taken as free) to T_colliding (taken as colliding) to
// the last free pose; no checks, no allocation.
void bisect_between(const DepthCollider& collider, const PointSet& points, const Transform& T_free,
                    const Transform& T_colliding, const DepthCollisionOptions& options, const ContactOptions& contact,
                    ContactResult& out) {
  const Intrinsics& k = collider.intrinsics();
  const Bounds& b = points.bounds();
  double lo = 0.0, hi = 1.0;
  for (out.iterations = 0; out.iterations < contact.max_iterations; ++out.iterations) {
    const Transform A = interpolate(T_free, T_colliding, lo), B = interpolate(T_free, T_colliding, hi);
    double px = 0.0, m = 0.0;
    for (int i = 0; i < 8; ++i) {
      const Vec3 a = A * corner_d(b, i), c = B * corner_d(b, i);
      m = std::max(m, (a - c).norm());
      Vec2 pa, pc;
      if (pinhole(k, a, pa) && pinhole(k, c, pc)) px = std::max(px, (pa - pc).norm());
    }
    if (px <= contact.resolution_px && m <= contact.resolution_m) break;
    const double mid = 0.5 * (lo + hi);
    const CollisionResult r = collider.test(points, interpolate(T_free, T_colliding, mid), options);
    if (r.collides) {
      hi = mid;
    } else {
      lo = mid;
      out.at_free = r;
    }
  }
  out.fraction = lo;
  out.colliding_fraction = hi;
  out.T_camera_object = interpolate(T_free, T_colliding, lo);
}

}  // namespace

Result<ContactResult> bisect_to_contact(const DepthCollider& collider, const PointSet& points,
                                        const Transform& T_free, const Transform& T_colliding,
                                        const DepthCollisionOptions& options, const ContactOptions& contact) {
  ContactResult out;
  out.at_free = collider.test(points, T_free, options);
  if (out.at_free.collides) {
    return fail(Errc::invalid_argument, "bisect to contact: the free end already collides (" +
                                            std::to_string(out.at_free.behind) + " of " +
                                            std::to_string(out.at_free.tested) +
                                            " points behind); give the last pose that was free");
  }
  if (!collider.test(points, T_colliding, options).collides) {
    return fail(Errc::invalid_argument,
                "bisect to contact: the colliding end does not collide; give the pose that was refused");
  }
  bisect_between(collider, points, T_free, T_colliding, options, contact, out);
  return out;
}

ConstrainedMotion constrain_motion(const DepthCollider& collider, const PointSet& points, const Transform& T_previous,
                                   const Transform& T_wanted, const DepthCollisionOptions& options,
                                   const SweepOptions& sweep_options, const ContactOptions& contact,
                                   bool restore_previous) {
  ConstrainedMotion out;
  out.sweep = sweep(collider, points, T_previous, T_wanted, options, sweep_options);
  if (!out.sweep.collides) {
    out.T_camera_object = T_wanted;
    return out;
  }
  out.blocked = true;
  out.T_camera_object = T_previous;
  out.fraction = 0.0;
  if (out.sweep.last_free == 0.0 && collider.test(points, T_previous, options).collides) {
    // The previous pose collides already: the world changed under the object (a new
    // depth map). It may leave to a free pose, and otherwise stays.
    if (!collider.test(points, T_wanted, options).collides) {
      out.T_camera_object = T_wanted;
      out.blocked = false;
      out.fraction = 1.0;
    }
    return out;
  }
  if (restore_previous) return out;
  ContactResult c;
  bisect_between(collider, points, interpolate(T_previous, T_wanted, out.sweep.last_free),
                 interpolate(T_previous, T_wanted, out.sweep.fraction), options, contact, c);
  out.T_camera_object = c.T_camera_object;
  out.fraction = out.sweep.last_free + c.fraction * (out.sweep.fraction - out.sweep.last_free);
  return out;
}

}  // namespace arkiosk::physics
