#include "arkiosk/physics/model_world.hpp"

#include <cmath>
#include <limits>

#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>

#include "held_contacts.hpp"

namespace arkiosk::physics {
namespace {

using Bvh = fcl::BVHModel<fcl::OBBRSSd>;

Result<std::shared_ptr<Bvh>> bvh_of(const TriangleMesh& mesh, const std::string& name) {
  if (mesh.vertices.empty() || mesh.triangles.empty()) {
    return fail(Errc::invalid_argument, "model '" + name + "': its mesh has no triangles");
  }
  std::vector<fcl::Vector3d> points;
  points.reserve(mesh.vertices.size());
  for (const Vec3& v : mesh.vertices) points.emplace_back(v.x(), v.y(), v.z());
  std::vector<fcl::Triangle> triangles;
  triangles.reserve(mesh.triangles.size());
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
    const auto& t = mesh.triangles[i];
    for (auto index : t)
      if (index >= mesh.vertices.size())
        return fail(Errc::invalid_argument, "model '" + name + "': triangle " + std::to_string(i) +
                                                " names vertex " + std::to_string(index) + " of " +
                                                std::to_string(mesh.vertices.size()));
    triangles.emplace_back(t[0], t[1], t[2]);
  }
  auto bvh = std::make_shared<Bvh>();
  if (bvh->beginModel(static_cast<int>(triangles.size()), static_cast<int>(points.size())) != fcl::BVH_OK ||
      bvh->addSubModel(points, triangles) != fcl::BVH_OK || bvh->endModel() != fcl::BVH_OK) {
    return fail(Errc::invalid_argument, "model '" + name + "': FCL could not build its hierarchy");
  }
  return bvh;
}

// The point of triangle (a, b, c) nearest to p (Ericson, Real-Time Collision Detection,
// 5.1.5: by the Voronoi region of p).
Vec3 closest_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + ab * (d1 / (d1 - d3));
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + ac * (d2 / (d2 - d6));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  const double denom = va + vb + vc;
  if (!(std::abs(denom) > 0.0)) return a;  // a degenerate triangle
  return a + ab * (vb / denom) + ac * (vc / denom);
}

fcl::Transform3d to_fcl(const Transform& T) {
  fcl::Transform3d out = fcl::Transform3d::Identity();
  out.linear() = T.linear();
  out.translation() = T.translation();
  return out;
}

}  // namespace

struct ModelWorld::Impl {
  struct Real {
    std::string name;
    std::shared_ptr<Bvh> bvh;
    fcl::Transform3d T_world_object;
    TriangleMesh world;  // the mesh in the world frame, to place contacts on its triangles
  };
  std::vector<Real> real;
  struct Object {
    std::string name;
    std::shared_ptr<Bvh> bvh;
  };
  std::vector<Object> objects;
  // Every contact of the last contacts() call, world frame, with its depth.
  std::vector<std::pair<Vec3, double>> contacts;
  void collect_contacts(int object, const fcl::Transform3d& pose) {
    contacts.clear();
    const auto& o = objects.at(static_cast<std::size_t>(object));
    for (const auto& r : real) {
      fcl::CollisionRequestd request(/*num_max_contacts=*/256, /*enable_contact=*/true);
      fcl::CollisionResultd result;
      fcl::collide(o.bvh.get(), pose, r.bvh.get(), r.T_world_object, request, result);
      // FCL's point for two crossing triangles may lie off the real one (a corner of the
      // object's triangle hanging over a table's edge): the contact is taken as the
      // nearest point of the real triangle (o2's primitive b2), which is on its surface.
      for (std::size_t i = 0; i < result.numContacts(); ++i) {
        const auto& c = result.getContact(i);
        Vec3 p(c.pos.x(), c.pos.y(), c.pos.z());
        if (c.b2 >= 0 && static_cast<std::size_t>(c.b2) < r.world.triangles.size()) {
          const auto& t = r.world.triangles[static_cast<std::size_t>(c.b2)];
          p = closest_on_triangle(p, r.world.vertices[t[0]], r.world.vertices[t[1]], r.world.vertices[t[2]]);
        }
        contacts.emplace_back(p, c.penetration_depth);
      }
    }
  }
};

Result<std::unique_ptr<ModelWorld>> ModelWorld::create(std::span<const RealModel> real) {
  std::unique_ptr<ModelWorld> world(new ModelWorld);
  world->impl_ = std::make_unique<Impl>();
  for (const RealModel& m : real) {
    auto bvh = bvh_of(m.mesh, m.name);
    if (!bvh) return tl::unexpected(bvh.error());
    TriangleMesh in_world = m.mesh;
    for (Vec3& v : in_world.vertices) v = m.T_world_object * v;
    world->impl_->real.push_back({m.name, std::move(*bvh), to_fcl(m.T_world_object), std::move(in_world)});
  }
  return world;
}

ModelWorld::~ModelWorld() = default;

Result<int> ModelWorld::add_object(const TriangleMesh& mesh, const std::string& name) {
  auto bvh = bvh_of(mesh, name);
  if (!bvh) return tl::unexpected(bvh.error());
  impl_->objects.push_back({name, std::move(*bvh)});
  return static_cast<int>(impl_->objects.size()) - 1;
}

ModelContact ModelWorld::query(int object, const Transform& T_world_object, bool clearance) const {
  const auto& o = impl_->objects.at(static_cast<std::size_t>(object));
  const fcl::Transform3d pose = to_fcl(T_world_object);
  ModelContact out;
  double nearest = std::numeric_limits<double>::infinity();
  for (const auto& r : impl_->real) {
    fcl::CollisionRequestd request;  // a yes/no answer: one contact is enough
    fcl::CollisionResultd result;
    fcl::collide(o.bvh.get(), pose, r.bvh.get(), r.T_world_object, request, result);
    if (result.isCollision()) {
      out.collides = true;
      out.with = r.name;
      out.clearance_m = 0.0;
      return out;
    }
    if (clearance) {
      fcl::DistanceRequestd dreq;
      fcl::DistanceResultd dres;
      fcl::distance(o.bvh.get(), pose, r.bvh.get(), r.T_world_object, dreq, dres);
      nearest = std::min(nearest, dres.min_distance);
    }
  }
  out.clearance_m = clearance ? nearest : 0.0;
  return out;
}

Result<std::unique_ptr<ModelCollisionWorld>> ModelCollisionWorld::create(std::span<const RealModel> real,
                                                                         const TriangleMesh& object,
                                                                         const Transform& T_world_camera) {
  if (real.empty()) return fail(Errc::invalid_argument, "model world: no registered real models to collide with");
  auto models = ModelWorld::create(real);
  if (!models) return tl::unexpected(models.error());
  auto id = (*models)->add_object(object, "virtual object");
  if (!id) return tl::unexpected(id.error());
  std::unique_ptr<ModelCollisionWorld> w(new ModelCollisionWorld);
  w->models_ = std::move(*models);
  w->object_ = *id;
  w->T_world_camera_ = T_world_camera;
  w->real_count_ = real.size();
  for (const RealModel& m : real)
    for (const Vec3& v : m.mesh.vertices) w->real_vertices_world_.push_back(m.T_world_object * v);
  return w;
}

ContactReport ModelCollisionWorld::query(const Transform& T_camera_object, const ContactQuery& q) {
  const Transform T_world_object = T_world_camera_ * T_camera_object;
  models_->impl_->collect_contacts(object_, to_fcl(T_world_object));
  const Transform T_object_world = T_world_object.inverse();
  ContactReport out;
  for (const auto& [p_world, depth] : models_->impl_->contacts) {
    const Vec3 p = T_object_world * p_world;
    if (!q.held.empty() && detail::distance_to_held(p, q.held) <= q.clearance_m) continue;
    ++out.penetrating;
    if (!out.has_deepest || depth > out.deepest_m) {
      out.has_deepest = true;
      out.deepest_m = depth;
      out.deepest_object = p;
    }
    const double far = q.held.empty() ? depth : detail::distance_to_held(p, q.held);
    if (!out.has_farthest || far > out.farthest_m) {
      out.has_farthest = true;
      out.farthest_m = far;
      out.farthest_object = p;
    }
  }
  out.collides = out.penetrating > 0;
  return out;
}

double ModelCollisionWorld::support_limit(const Vec3& g_camera) const {
  const Vec3 g_world = T_world_camera_.linear() * g_camera;
  double limit = -std::numeric_limits<double>::infinity();
  const Vec3 camera_in_world = T_world_camera_.translation();
  for (const Vec3& v : real_vertices_world_) limit = std::max(limit, g_world.dot(v - camera_in_world));
  return limit;
}

std::string ModelCollisionWorld::describe() const {
  return "model world: " + std::to_string(real_count_) + " registered real model(s) through FCL";
}

}  // namespace arkiosk::physics
