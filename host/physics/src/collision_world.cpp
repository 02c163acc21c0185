#include "arkiosk/physics/collision_world.hpp"

#include "held_contacts.hpp"

#include <cmath>
#include <limits>

namespace arkiosk::physics {
using detail::distance_to_held;

Result<DepthWorld> DepthWorld::create(const DepthCollider& collider, const PointSet& points,
                                      const DepthCollisionOptions& options) {
  if (auto ok = check_options(options); !ok) return tl::unexpected(ok.error());
  DepthCollisionOptions o = options;
  if (o.vote_fraction == 0.0) o.exact_counts = false;  // the same outcome, faster
  return DepthWorld(collider, points, o);
}

ContactReport DepthWorld::query(const Transform& T_camera_object, const ContactQuery& q) {
  last_ = collider_->test(*points_, T_camera_object, options_, behind_);
  ContactReport out;
  out.out_of_view = last_.outside == points_->size();
  const auto pts = points_->points();
  std::uint32_t blocking = 0;
  for (std::uint32_t k = 0; k < last_.written; ++k) {
    const Vec3 p = pts[behind_[k]].cast<double>();
    if (!q.held.empty() && distance_to_held(p, q.held) <= q.clearance_m) continue;
    ++blocking;
    const Vec3 pc = T_camera_object * p;
    // Penetration along the ray: Z - depth (the depth test's own measure).
    const auto px = collider_->camera().project(pc);
    double depth_excess = 0.0;
    if (px && collider_->camera().contains(*px)) {
      const float d = collider_->depth_at(static_cast<int>(std::floor(px->x() + 0.5)),
                                          static_cast<int>(std::floor(px->y() + 0.5)));
      depth_excess = d > 0.0f ? pc.z() - d : 0.0;
    }
    if (!out.has_deepest || depth_excess > out.deepest_m) {
      out.has_deepest = true;
      out.deepest_m = depth_excess;
      out.deepest_object = p;
    }
    const double far = q.held.empty() ? depth_excess : distance_to_held(p, q.held);
    if (!out.has_farthest || far > out.farthest_m) {
      out.has_farthest = true;
      out.farthest_m = far;
      out.farthest_object = p;
    }
  }
  out.penetrating = blocking;
  // The vote over what is left once the held patches are taken out.
  const std::uint32_t excluded = last_.behind - blocking;
  const double tested = static_cast<double>(last_.tested - excluded);
  out.collides = blocking > 0 && static_cast<double>(blocking) > options_.vote_fraction * tested;
  return out;
}

double DepthWorld::support_limit(const Vec3& g) const {
  if (!collider_->has_data()) return -std::numeric_limits<double>::infinity();
  const Vec3& lo = collider_->data_min();
  const Vec3& hi = collider_->data_max();
  double best = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < 8; ++i) {
    const Vec3 c((i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(), (i & 4) ? hi.z() : lo.z());
    best = std::max(best, g.dot(c));
  }
  return best;
}

std::string DepthWorld::describe() const {
  const ImageSize s = collider_->size();
  return "depth map " + std::to_string(s.width) + "x" + std::to_string(s.height) + ", " +
         std::to_string(points_->size()) + " test points (" + to_string(points_->kind()) + "), tolerance " +
         std::to_string(options_.tolerance_m) + " m, vote " + std::to_string(options_.vote_fraction) +
         ", out of view " + std::string(name_of(options_.out_of_view));
}

}  // namespace arkiosk::physics
