#pragma once
// What gravity settling asks of the real world, behind one interface, so that the
// depth-map world (DepthWorld, here) and a model-based world (registered meshes through
// FCL, later) settle objects the same way. A world is bound to one virtual object: it
// knows that object's geometry (a PointSet here, a mesh for FCL).
//
// Contacts: a world reports, for a pose, whether the object penetrates the real surfaces
// and which of its points do (object frame). Settling holds up to three contacts; a
// penetrating point within `clearance_m` of what is held (the contact point; the line
// through two contacts; the nearest edge line of three) belongs to that contact's patch
// and does not block, so a dense mesh can pivot on a corner, or turn about an edge,
// whose neighbouring vertices sit on the surface too.
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "arkiosk/core/transform.hpp"
#include "arkiosk/physics/depth_collision.hpp"
#include "arkiosk/physics/point_set.hpp"

namespace arkiosk::physics {

struct ContactQuery {
  std::span<const Vec3> held;  // contacts already held, object frame (0 to 3)
  double clearance_m = 0.0;    // penetrating points this close to the held set do not count
};

struct ContactReport {
  bool collides = false;         // after the clearance rule
  bool out_of_view = false;      // the world cannot see any of the object (depth world)
  std::uint32_t penetrating = 0;  // points that block, after the clearance rule
  // The penetrating point that goes deepest, object frame.
  bool has_deepest = false;
  Vec3 deepest_object = Vec3::Zero();
  double deepest_m = 0.0;
  // The penetrating point farthest from the held contacts (from the point with one, from
  // the line through them with two), object frame; the deepest when none is held.
  bool has_farthest = false;
  Vec3 farthest_object = Vec3::Zero();
  double farthest_m = 0.0;
};

class CollisionWorld {
 public:
  virtual ~CollisionWorld() = default;
  // The object at T_camera_object against the real world. No allocation.
  virtual ContactReport query(const Transform& T_camera_object, const ContactQuery& query) = 0;
  // The greatest value of dot(g_camera, p) over every real surface point p the world
  // knows (camera frame), or +infinity when it cannot say: an object all of whose points
  // lie beyond it along g can fall forever without support.
  virtual double support_limit(const Vec3& g_camera) const = 0;
  virtual std::string describe() const = 0;
};

// The depth-map world: a DepthCollider's map, the object's point set and the collision
// options. Penetrating means behind the depth map (depth_collision.hpp); the vote of
// the options applies after the clearance rule. With vote 0 it tests with exact_counts
// off (the same outcome, faster). Holds references: the collider and
// the point set must outlive it.
class DepthWorld final : public CollisionWorld {
 public:
  static Result<DepthWorld> create(const DepthCollider& collider, const PointSet& points,
                                   const DepthCollisionOptions& options);
  ContactReport query(const Transform& T_camera_object, const ContactQuery& query) override;
  double support_limit(const Vec3& g_camera) const override;
  std::string describe() const override;
  const CollisionResult& last() const { return last_; }  // the depth test of the last query

 private:
  DepthWorld(const DepthCollider& c, const PointSet& p, const DepthCollisionOptions& o)
      : collider_(&c), points_(&p), options_(o), behind_(p.size()) {}
  const DepthCollider* collider_;
  const PointSet* points_;
  DepthCollisionOptions options_;
  std::vector<std::uint32_t> behind_;  // preallocated: every point's index fits
  CollisionResult last_;
};

}  // namespace arkiosk::physics
