#pragma once
// Model-based collision, which the paper left unexplored: a virtual object's mesh
// against the registered real objects' meshes, with FCL (bounding-volume hierarchies of
// oriented boxes and swept spheres, exact triangle tests at the leaves) rather than
// hand-written geometry. Meshes are surfaces: an object is found colliding when its
// surface touches or crosses a real surface, so a motion must be checked in steps (as
// the swept check and gravity settling do), not only at its end.
#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "arkiosk/core/error.hpp"
#include "arkiosk/core/transform.hpp"
#include "arkiosk/physics/collision_world.hpp"

namespace arkiosk::physics {

struct TriangleMesh {
  std::vector<Vec3> vertices;                         // in the object's frame, metres
  std::vector<std::array<std::uint32_t, 3>> triangles;  // indices into vertices
};

struct RealModel {
  std::string name;
  TriangleMesh mesh;
  Transform T_world_object = Transform::Identity();
};

class ModelCollisionWorld;

struct ModelContact {
  bool collides = false;
  std::string with;            // the real model touched (the first one found)
  double clearance_m = 0.0;    // when free: the distance to the nearest real model
};

class ModelWorld {
 public:
  // Fails naming a model whose mesh is empty or has an index out of range.
  static Result<std::unique_ptr<ModelWorld>> create(std::span<const RealModel> real);
  ~ModelWorld();

  // A virtual object's mesh, prepared once; its handle for the queries.
  Result<int> add_object(const TriangleMesh& mesh, const std::string& name);

  // Whether the object at this pose touches a real model; with `clearance`, how far
  // it is from the nearest one when it does not (slower: a distance query).
  ModelContact query(int object, const Transform& T_world_object, bool clearance = false) const;

  struct Impl;

 private:
  friend class ModelCollisionWorld;  // reads the contacts of its own queries
  ModelWorld() = default;
  std::unique_ptr<Impl> impl_;
};

// The model-based world for gravity settling and the constraint: one virtual object's
// mesh against the registered real models, through FCL's contacts. Queries come in the
// camera frame, as for the depth world; `T_world_camera` places the camera. The
// penetrating points are FCL's contact points (where the object's triangles cross the
// real ones), in the object frame; the clearance rule applies to them as to depth points.
// FCL allocates inside its queries, so this world is for settling and the `drop` verb;
// the real-time loop's per-sample check uses the depth world.
class ModelCollisionWorld final : public CollisionWorld {
 public:
  static Result<std::unique_ptr<ModelCollisionWorld>> create(std::span<const RealModel> real,
                                                             const TriangleMesh& object,
                                                             const Transform& T_world_camera);
  ContactReport query(const Transform& T_camera_object, const ContactQuery& query) override;
  double support_limit(const Vec3& g_camera) const override;
  std::string describe() const override;

 private:
  ModelCollisionWorld() = default;
  std::unique_ptr<ModelWorld> models_;
  int object_ = -1;
  Transform T_world_camera_ = Transform::Identity();
  std::vector<Vec3> real_vertices_world_;  // for the support limit
  std::size_t real_count_ = 0;
};

}  // namespace arkiosk::physics
