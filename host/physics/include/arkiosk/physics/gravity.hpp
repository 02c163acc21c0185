#pragma once
// Gravity settling (paper, 6.2): a virtual object moves along a gravity vector until it
// rests on real surfaces with three contacts.
//
// Gravity is given in screen space: x right, y down the screen, z into the screen (away
// from the viewer); the default (0, 1, 0) is "straight down on the screen". The screen
// is the camera's image, so screen axes are the camera frame's (core/camera.hpp: x right,
// y down, z forward) and g_camera = R_camera_screen * g_screen, with R_camera_screen the
// identity unless the display is mounted turned against the camera. Gravity in object
// coordinates is R_camera_object^T * g_camera (gravity_in_object). Any direction may be
// given (walls: sideways; "into the scene": z); only its direction matters.
//
// The steps, all in the camera frame:
//   fall   translate along g by a step that moves no bounding-box corner more than
//          step_px pixels (first order, at each corner's depth; at most
//          max_translation_step_m when the motion runs along the rays). On a collision
//          the step is bisected to the contact: the last free pose is kept, and the
//          point that goes deepest half a pixel further (contact_probe_px) is the first
//          contact.
//   pivot  rotate about the contact under the torque gravity gives about it: axis
//          (contact -> centroid) x g, steps that move no corner more than step_px, until
//          a second contact (bisected the same way).
//   hinge  rotate about the line through the two contacts, towards the side of the
//          centroid, until a third contact.
// Contacts found together (a face landing flat) are taken together, farthest apart
// first, at least min_contact_separation (a share of the object's diagonal) apart. With
// three, the object rests when its centroid lies over the triangle (along g); otherwise
// it turns on about the edge it hangs over. If the centroid passes below a pivot (tipping
// off an edge) the contact lets go and the object falls again.
//
// An object whose centroid lies exactly over its one contact or its two (a box dropped
// level touches with one corner first and the opposite one next) has no torque: it is
// tipped deterministically (about an axis across g, or to one side of the hinge), as
// any disturbance would; the next contact then comes within a step.
//
// It always ends: resting; the step limit; out of view (the world sees none of the
// object); no support (every corner lies beyond the lowest real surface along g, so
// nothing can ever stop it); stuck (blocked only by points of the contacts it holds, so
// it can turn no further); or it starts in collision.
#include <array>
#include <cstdint>

#include "arkiosk/core/camera.hpp"
#include "arkiosk/core/enum_names.hpp"
#include "arkiosk/core/error.hpp"
#include "arkiosk/core/transform.hpp"
#include "arkiosk/physics/collision_world.hpp"
#include "arkiosk/physics/point_set.hpp"

namespace arkiosk::physics {

// The frame a configured gravity direction is given in: the screen's (x right, y down,
// z into the screen; the paper's) or the world's, carried into the screen's by the camera.
enum class GravityFrame { screen, world };
inline constexpr EnumName<GravityFrame> kGravityFrameNames[] = {
    {GravityFrame::screen, "screen", "Screen"},
    {GravityFrame::world, "world", "World"},
};
constexpr std::span<const EnumName<GravityFrame>> enum_names(GravityFrame) { return kGravityFrameNames; }
// `g` given in `frame`, on the screen of a camera at `R_world_camera`.
inline Vec3 gravity_on_screen(GravityFrame frame, const Vec3& g, const Mat3& R_world_camera) {
  return frame == GravityFrame::world ? Vec3(R_world_camera.transpose() * g) : g;
}

struct GravityOptions {
  Vec3 gravity_screen = Vec3(0.0, 1.0, 0.0);  // x right, y down, z into the screen
  Mat3 R_camera_screen = Mat3::Identity();
  double step_px = 1.0;                 // the largest image motion of a corner per step
  double max_translation_step_m = 0.005;
  double max_rotation_step_rad = 0.02;
  double contact_resolution_px = 1.0 / 32.0;  // bisection stops when the bracket moves less
  double contact_resolution_m = 1e-4;         // ... and less than this in space
  double contact_probe_px = 0.5;              // touching: would collide within this much more motion
  double min_contact_separation = 0.1;        // share of the bounds' diagonal between contacts
  int max_steps = 20000;
};

// Fails on a zero or non-finite gravity, a non-rotation R_camera_screen, or a step,
// resolution, separation or limit that is not positive and finite (naming it).
Status check_options(const GravityOptions& options);

// The unit gravity direction in the camera frame, and in the object frame at a pose.
Vec3 gravity_in_camera(const GravityOptions& options);
Vec3 gravity_in_object(const Vec3& g_camera, const Transform& T_camera_object);

// What settling needs of the object beyond the world: its box (for the pixel rule) and
// its centroid (the torque's lever), both in the object frame.
struct Body {
  Bounds bounds;
  Vec3 centroid_object = Vec3::Zero();
  static Body of(const Bounds& bounds) { return {bounds, bounds.center().cast<double>()}; }
};

enum class SettleStop { running, resting, step_limit, out_of_view, no_support, stuck, starts_in_collision };
const char* to_string(SettleStop stop);   // a short name: "resting", "no_support", ...
const char* describe(SettleStop stop);    // a sentence for people

enum class SettlePhase { fall, pivot, hinge, done };
const char* to_string(SettlePhase phase);

struct SettleResult {
  SettleStop stop = SettleStop::running;
  Transform T_camera_object = Transform::Identity();
  int contact_count = 0;
  std::array<Vec3, 3> contacts_object{};  // object frame
  std::array<Vec3, 3> contacts_camera{};  // camera frame, at the final pose
  bool stable = false;        // resting with the centroid over the contact triangle
  std::int64_t steps = 0;     // motion steps (each bisected contact counts as one)
  std::int64_t queries = 0;   // world queries, bisection and probes included
  int releases = 0;           // contacts let go (tipping off an edge, turning on)
  double seconds = 0.0;       // time spent in steps
  Vec3 gravity_camera = Vec3::Zero();
  Vec3 gravity_object = Vec3::Zero();  // at the final pose
};

// Settles step by step (the real-time loop runs one step per tick and draws the fall)
// or all at once (settle). No allocation after create.
class Settler {
 public:
  // Fails on bad options or intrinsics. The world must outlive the settler.
  static Result<Settler> create(CollisionWorld& world, const Body& body, const Transform& T_camera_object,
                                const Intrinsics& intrinsics, const GravityOptions& options = {});
  // One motion step with its contact search; false once settling has stopped.
  bool step();
  bool done() const { return result_.stop != SettleStop::running; }
  SettlePhase phase() const { return phase_; }
  const SettleResult& result() const { return result_; }

 private:
  Settler(CollisionWorld& world, const Body& body, const Transform& T, const Intrinsics& k, const GravityOptions& o);
  Transform motion(double param) const;           // the current phase's motion by param
  void rates(double& px_per_unit, double& m_per_unit) const;
  ContactReport ask(const Transform& T);
  void stop(SettleStop why);
  void take_contacts(const Transform& T_probe);
  void choose_phase();
  void start();

  CollisionWorld* world_;
  Body body_;
  Intrinsics k_;
  GravityOptions o_;
  Vec3 g_;                // camera frame, unit
  double separation_m_;   // min_contact_separation in metres
  double support_;        // world's support limit along g
  SettlePhase phase_ = SettlePhase::fall;
  Vec3 axis_point_ = Vec3::Zero(), axis_ = Vec3::UnitX();  // camera frame, for pivot and hinge
  std::array<Vec3, 3> held_{};                            // object frame
  int held_count_ = 0;
  SettleResult result_;
};

// Settles to the end. Fails like Settler::create.
Result<SettleResult> settle(CollisionWorld& world, const Body& body, const Transform& T_camera_object,
                            const Intrinsics& intrinsics, const GravityOptions& options = {});

}  // namespace arkiosk::physics
