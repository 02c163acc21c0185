#pragma once
// Depth-based collision (paper, 6.1): each test point of a virtual object goes into
// camera coordinates, projects to a pixel of the real world's depth map, and collides
// when its camera-space Z lies behind the depth stored there:
//
//     behind  <=>  Z_point > depth(pixel) + tolerance_m
//
// The object collides by DepthLab's vote: when the share of tested points that are
// behind exceeds vote_fraction (0: any single point, the paper's rule).
//
// The no-data policy (DESIGN.md): a pixel that holds 0 or NaN has no data, and a point
// that projects onto it never collides; it is counted in `no_data`, outside the vote. A
// point behind the camera (Z <= 0) or outside the image counts in `outside`; by default
// it is free too (OutOfView::free). With OutOfView::collides it counts as tested and
// behind, so an object cannot be carried out of the camera's view.
//
// The pixel of a point is the nearest one (centres on integers, core/camera.hpp). With
// lens distortion the points project through the full model (CameraModel::project),
// more slowly, and the hierarchy tests every vertex; without it the projection is the
// pinhole of Eq. 1 in float.
//
// A DepthCollider holds one depth map (a copy) and a min-depth pyramid over it, built
// once per map (create/update); tests then allocate nothing. For the hierarchy a box is
// settled as a whole when its projected footprint (the rectangle around its corners'
// pixels, exact for a pinhole: a box's image is the hull of its corners' images) lies in
// the image:
//   free       every footprint pixel has data and the box's largest Z is no more than
//              the least depth there plus the tolerance (so no vertex inside is behind;
//              see exact_counts for footprints with some pixels without data);
//   no data    no footprint pixel has data;
//   outside    the box lies behind the camera or off the image.
// Otherwise its children (at a leaf, its vertices) are tested. So the hierarchy gives
// exactly the counts of testing every vertex; only `evaluated` (the vertices projected
// one by one) and the deepest point (see CollisionResult) differ.
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "arkiosk/core/camera.hpp"
#include "arkiosk/core/depth.hpp"
#include "arkiosk/core/error.hpp"
#include "arkiosk/core/transform.hpp"
#include "arkiosk/physics/point_set.hpp"

namespace arkiosk::physics {

enum class OutOfView {
  free,      // points outside the image or behind the camera never collide (default)
  collides,  // they count as tested and behind: the object must stay in view
};
inline constexpr EnumName<OutOfView> kOutOfViewNames[] = {
    {OutOfView::free, "free", "Free"},
    {OutOfView::collides, "collides", "Collides"},
};
constexpr std::span<const EnumName<OutOfView>> enum_names(OutOfView) { return kOutOfViewNames; }

struct DepthCollisionOptions {
  double tolerance_m = 0.0;    // a point is behind when Z > depth + tolerance (>= 0)
  double vote_fraction = 0.0;  // collides when behind / tested > this, in [0, 1)
  OutOfView out_of_view = OutOfView::free;
  // Hierarchy only: boxes whose largest Z comes within this much of (depth + tolerance)
  // are opened, so that `deepest_m` is exact for every point that comes that close.
  double near_margin_m = 0.0;
  // Hierarchy only. True: every count is what testing each vertex gives. False: a box
  // in front of all the data under its footprint, part of which has no data, is settled
  // as free without telling its points over data from those over none; they count as
  // tested. `collides` and `behind` do not change, so with vote_fraction 0 the outcome
  // is the same, faster (DepthWorld does this for gravity); with a vote the denominator
  // would grow.
  bool exact_counts = true;
};

// Fails unless the tolerance and margin are finite and >= 0 and the vote in [0, 1).
Status check_options(const DepthCollisionOptions& options);

struct CollisionResult {
  bool collides = false;
  std::uint32_t tested = 0;     // points in view with depth data (the vote's denominator)
  std::uint32_t behind = 0;     // of those, Z > depth + tolerance: inside or through the real surface
  std::uint32_t no_data = 0;    // in view, on a pixel without data: never collide
  std::uint32_t outside = 0;    // behind the camera or off the image
  std::uint32_t evaluated = 0;  // points projected one by one (the rest settled by their box)
  std::uint32_t boxes = 0;      // hierarchy boxes visited
  std::uint32_t written = 0;    // indices written to the caller's behind buffer
  // The largest Z - depth among the evaluated points (metres; > tolerance_m means it is
  // behind), and its index in PointSet::points(); -infinity / -1 when none was evaluated.
  // For the bounding-box and vertex sets it is over every tested point; for the
  // hierarchy over every point whose Z - depth exceeds tolerance_m - near_margin_m.
  float deepest_m = -std::numeric_limits<float>::infinity();
  std::int32_t deepest_index = -1;

  double behind_fraction() const { return tested == 0 ? 0.0 : static_cast<double>(behind) / tested; }
};

class DepthCollider {
 public:
  // Fails when the intrinsics are not usable for the map's size or the map's buffer
  // does not hold width x height values.
  static Result<DepthCollider> create(const Intrinsics& intrinsics, const DepthMap& depth);

  // A new map of the same size: copies it and rebuilds the pyramid without allocating.
  // A map of another size reallocates. Fails like create, keeping the old map.
  Status update(const DepthMap& depth);

  // Tests the points at T_camera_object. When `behind_out` is given, the indices (into
  // points.points()) of behind points are written to it in order, up to its size.
  // Allocates nothing; check the options once with check_options (here they are used
  // as given).
  CollisionResult test(const PointSet& points, const Transform& T_camera_object,
                       const DepthCollisionOptions& options, std::span<std::uint32_t> behind_out = {}) const;

  const Intrinsics& intrinsics() const { return camera_.intrinsics(); }
  const CameraModel& camera() const { return camera_; }
  ImageSize size() const { return camera_.size(); }
  // Depth at a pixel (metres), 0 where there is no data.
  float depth_at(int col, int row) const { return z_[static_cast<std::size_t>(row) * width_ + col]; }
  // The camera-space box holding every pixel with data (pinhole rays); empty when the map
  // has no data at all. Gravity uses it to know when nothing is left below an object.
  bool has_data() const { return has_data_; }
  const Vec3& data_min() const { return data_min_; }
  const Vec3& data_max() const { return data_max_; }

 private:
  explicit DepthCollider(const CameraModel& camera) : camera_(camera) {}
  void rebuild();
  struct Level {
    int width = 0, height = 0;
    std::vector<float> min_z;         // least depth among the footprint's pixels with data (+inf: none)
    std::vector<std::uint8_t> flags;  // bit 0: some pixel has data; bit 1: every pixel has
  };
  CameraModel camera_;
  int width_ = 0, height_ = 0;
  std::vector<float> z_;  // the map, no-data as 0
  std::vector<Level> levels_;
  bool has_data_ = false;
  Vec3 data_min_ = Vec3::Zero(), data_max_ = Vec3::Zero();

  friend struct ColliderAccess;
};

// ---- motion ----------------------------------------------------------------------

// The swept check: poses between T_from and T_to (translation linear, rotation slerp,
// core's interpolate) sampled so that no corner of the object's bounding box moves more
// than step_px pixels between samples (at least min_fraction_step of the motion per
// sample), so a fast motion cannot tunnel through a real object that is thin on the
// image. T_from is taken as free and not tested.
struct SweepOptions {
  double step_px = 1.0;
  double min_fraction_step = 1e-4;  // at most 1 / this samples
};
Status check_options(const SweepOptions& options);

struct SweepResult {
  bool collides = false;
  double fraction = 1.0;       // the first sample that collides (1 when none does)
  double last_free = 1.0;      // the sample before it (0 when the first sample collides)
  std::uint32_t samples = 0;   // poses tested
  CollisionResult at_hit;      // the test at `fraction` (or at T_to when free)
};
SweepResult sweep(const DepthCollider& collider, const PointSet& points, const Transform& T_from,
                  const Transform& T_to, const DepthCollisionOptions& options, const SweepOptions& sweep_options = {});

// Bisection to the last free pose on the path from a free T_free to a colliding
// T_colliding (interpolate): it stops when neither end's bounding-box corners differ by
// more than resolution_px in the image and resolution_m in space, or after
// max_iterations. The paper restores the previous pose; this stops at the contact.
struct ContactOptions {
  double resolution_px = 1.0 / 32.0;
  double resolution_m = 1e-4;
  int max_iterations = 60;
};
struct ContactResult {
  Transform T_camera_object = Transform::Identity();  // the last free pose found
  double fraction = 0.0;                              // along the path, in [0, 1)
  double colliding_fraction = 1.0;                    // the bracket's colliding end
  int iterations = 0;
  CollisionResult at_free;  // the test at T_camera_object
};
// Fails when T_free collides or T_colliding does not (naming which).
Result<ContactResult> bisect_to_contact(const DepthCollider& collider, const PointSet& points,
                                        const Transform& T_free, const Transform& T_colliding,
                                        const DepthCollisionOptions& options, const ContactOptions& contact = {});

// The constraint of one manipulation sample: the new pose when the sweep from the
// previous (free) one is free; otherwise the last free pose before the contact
// (bisected), or the previous pose itself with restore_previous (the paper). When the
// previous pose itself collides (the depth map changed under the object), the new pose
// is taken if it is free, else the object stays. Allocates nothing.
struct ConstrainedMotion {
  Transform T_camera_object = Transform::Identity();
  bool blocked = false;
  double fraction = 1.0;  // how far along the motion the object got
  SweepResult sweep;
};
ConstrainedMotion constrain_motion(const DepthCollider& collider, const PointSet& points, const Transform& T_previous,
                                   const Transform& T_wanted, const DepthCollisionOptions& options,
                                   const SweepOptions& sweep_options = {}, const ContactOptions& contact = {},
                                   bool restore_previous = false);

// The largest image motion, in pixels per unit of s, of any corner of `bounds` when the
// object moves from T_a (s = 0) to T_b (s = 1) along interpolate(), evaluated at s
// (pinhole, first order). Points behind the camera are ignored.
double pixel_rate(const Intrinsics& intrinsics, const Bounds& bounds, const Transform& T_a, const Transform& T_b,
                  double s);

}  // namespace arkiosk::physics
