#include "arkiosk/physics/model_world.hpp"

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
      for (std::size_t i = 0; i < result.numContacts(); ++i) {
        const auto& c = result.getContact(i);
        contacts.emplace_back(Vec3(c.pos.x(), c.pos.y(), c.pos.z()), c.penetration_depth);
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
    world->impl_->real.push_back({m.name, std::move(*bvh), to_fcl(m.T_world_object)});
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
