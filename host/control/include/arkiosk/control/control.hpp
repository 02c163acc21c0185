#pragma once
// host/control: what moves the virtual objects. The pointer's manipulation (paper, 6.1),
// the real-time loop that runs it for every tracker sample (with gravity once the object
// is let go), a scene seen by host/physics, and the drop of a scene's objects under
// gravity until they rest on the real surfaces (6.2). Pure but for the loop's thread
// and the depth map rendered headless; nothing here reads the configuration: the caller
// gives every option.
#include <array>
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "arkiosk/core/depth.hpp"
#include "arkiosk/core/enum_names.hpp"
#include "arkiosk/core/error.hpp"
#include "arkiosk/core/latest_value.hpp"
#include "arkiosk/core/periodic_thread.hpp"
#include "arkiosk/core/spsc_queue.hpp"
#include "arkiosk/core/time.hpp"
#include "arkiosk/core/transform.hpp"
#include "arkiosk/physics/collision_world.hpp"
#include "arkiosk/physics/depth_collision.hpp"
#include "arkiosk/physics/gravity.hpp"
#include "arkiosk/physics/model_world.hpp"
#include "arkiosk/physics/point_set.hpp"
#include "arkiosk/render/scene.hpp"
#include "arkiosk/tracker/pose_history.hpp"
#include "arkiosk/tracker/report.hpp"

namespace arkiosk::control {

// ---- Manipulation ---------------------------------------------------------------------
// Manipulation (paper, section 6.1): while the pointer's button is held, a virtual
// object follows the pointer's tip with the offset it had when grabbed, and every
// tracker sample is checked against the real world's depth map. A motion that would
// collide is refused: the object stops at the contact (bisected), or, with
// restore_previous, stays where it was (the paper). The swept check keeps a fast motion
// from tunnelling through a thin real object.
//
// The tip is the pointer calibration's offset (calib/pivot.hpp, Eq. 2) carried by the
// pointer receiver's pose: T_world_tip = T_world_tracker * T_tracker_rcv_pointer *
// Translation(tip_in_receiver), oriented as the receiver. A press (the button going down
// on a sample with a fix; held from the first sample counts) grabs the object when the
// tip lies within grab_radius_m of its bounding box. A sample without a fix moves nothing.
//
// Pure and single-threaded; once created, update() allocates nothing, so the real-time
// loop calls it for every sample.

// A rigid transform as plain numbers: trivially copyable (Eigen's types are not), so it
// crosses the real-time loop's lock-free channels.
struct PackedPose {
  double quaternion_wxyz[4] = {1, 0, 0, 0};
  double translation_m[3] = {0, 0, 0};
  static PackedPose of(const Transform& T);
  Transform transform() const;
};

// One pointer sample as the tracker gave it.
struct PointerSample {
  TimeNs t_ns = 0;
  bool valid = false;   // the tracker has a fix on the pointer receiver
  bool button = false;  // the pointer's button
  PackedPose T_tracker_rcv;  // the pointer receiver
};
PointerSample pointer_sample(TimeNs t_ns, bool valid, bool button, const Transform& T_tracker_rcv_pointer);

struct ManipulationSetup {
  Vec3 tip_in_receiver = Vec3::Zero();                  // the pointer calibration
  Transform T_world_tracker = Transform::Identity();    // the tracker's registration
  Transform T_world_camera = Transform::Identity();     // where the depth map was seen from
  double grab_radius_m = 0.05;
  physics::DepthCollisionOptions collision;
  physics::SweepOptions sweep;
  physics::ContactOptions contact;
  bool restore_previous = false;  // the paper's constraint instead of stopping at the contact
};

struct ManipulationStep {
  bool held = false;       // the object follows the tip
  bool grabbed = false;    // this sample grabbed it
  bool released = false;   // this sample let it go
  bool checked = false;    // the motion was collision-checked (held, with a fix, not the grab itself)
  bool blocked = false;    // the motion was refused (partly or wholly)
  double fraction = 1.0;   // how far along the wanted motion it got
  std::uint32_t swept = 0; // poses the swept check tested
};

class Manipulator {
 public:
  // The collider and the point set must outlive it. Fails on bad collision or sweep
  // options, a non-finite setup, or a negative grab radius.
  static Result<Manipulator> create(const physics::DepthCollider& collider, const physics::PointSet& points,
                                    const ManipulationSetup& setup, const Transform& T_world_object);

  ManipulationStep update(const PointerSample& sample);

  // Puts the object somewhere (gravity settling moves it too); lets go of it.
  void place(const Transform& T_world_object);

  const Transform& T_world_object() const { return T_world_object_; }
  Transform T_camera_object() const { return T_camera_world_ * T_world_object_; }
  bool held() const { return held_; }
  bool has_tip() const { return has_tip_; }
  const Vec3& tip_world() const { return tip_world_; }  // the last valid sample's tip
  const ManipulationSetup& setup() const { return setup_; }
  const physics::DepthCollider& collider() const { return *collider_; }
  const physics::PointSet& points() const { return *points_; }

 private:
  Manipulator(const physics::DepthCollider& c, const physics::PointSet& p, const ManipulationSetup& s,
              const Transform& T);
  const physics::DepthCollider* collider_;
  const physics::PointSet* points_;
  ManipulationSetup setup_;
  Transform T_camera_world_;
  Transform T_world_object_;
  Transform T_tip_object_ = Transform::Identity();  // the grab offset
  Vec3 tip_world_ = Vec3::Zero();
  bool held_ = false, button_ = false, has_tip_ = false;
};

// ---- The real-time loop -----------------------------------------------------------------
// The real-time loop (DESIGN.md): its own thread at the tracker's rate (1 kHz), with
// SCHED_FIFO and locked memory when permitted (core/periodic_thread.hpp). Each tick it
// takes every pointer sample the tracker's reader thread queued (a lock-free SPSC
// queue), runs manipulation on each one, so every sample is checked for collision, and,
// once the object is let go, takes one gravity-settling step. It publishes the object's
// pose to the render thread through a triple buffer (core/latest_value.hpp). A tick
// allocates nothing, takes no lock and logs nothing.

// The pointer receiver of a tracker report, stamped with its host time.
PointerSample pointer_sample_of(const tracker::PoseReport& report, TimeNs t_ns);

// What the render thread gets: trivially copyable.
struct ObjectPose {
  std::uint64_t tick = 0;       // the loop's tick that published it
  std::uint64_t samples = 0;    // pointer samples taken so far
  TimeNs sample_t_ns = 0;       // the newest sample's time (0 before the first)
  PackedPose T_world_object;
  bool held = false;
  bool blocked = false;         // the newest held sample was refused (partly or wholly)
  bool settling = false;        // falling under gravity
  physics::SettleStop settled = physics::SettleStop::running;  // how the last settling ended
};

struct LoopOptions {
  PeriodicOptions periodic;            // 1 kHz, SCHED_FIFO when permitted
  std::size_t queue_capacity = 1024;   // samples the tracker may queue ahead of a late tick
  bool settle_on_release = true;       // let go of, the object falls (paper, 6.2)
  physics::GravityOptions gravity;
};

struct LoopStats {
  std::uint64_t ticks = 0;
  std::uint64_t samples = 0;    // taken from the queue and run through manipulation
  std::uint64_t dropped = 0;    // offered while the queue was full
  std::uint64_t checked = 0;    // samples that moved a held object (each one collision-checked)
  std::uint64_t blocked = 0;    // of those, refused
  std::uint64_t grabs = 0, releases = 0;
  std::uint64_t settles = 0;    // settling runs that ended
  std::uint64_t settle_steps = 0;
  std::uint64_t settle_failures = 0;  // releases whose fall could not start (a non-finite pose)
  physics::SettleStop last_settle = physics::SettleStop::running;
  JitterStats jitter;
  std::string scheduling;
};

class RealtimeLoop {
 public:
  // Starts the thread. `gravity_world`, bound to the same object, is needed when
  // settle_on_release is set: a DepthWorld over the manipulator's collider, with the
  // same collision options (ModelCollisionWorld runs FCL, which allocates in its
  // queries, so it is for `arkiosk drop`, not for the tick). It and what the manipulator
  // references must outlive the loop. Gravity's pixel rule uses the collider's camera.
  // Fails on bad options, body or gravity, checked here so that a tick never meets one.
  static Result<std::unique_ptr<RealtimeLoop>> start(const Manipulator& manipulator,
                                                     physics::CollisionWorld* gravity_world,
                                                     const physics::Body& body, const LoopOptions& options = {});
  ~RealtimeLoop();  // stops
  RealtimeLoop(const RealtimeLoop&) = delete;
  RealtimeLoop& operator=(const RealtimeLoop&) = delete;

  // From one producer thread (the tracker's listener): false when the queue is full.
  bool offer(const PointerSample& sample);
  // From one consumer thread (the render loop): the newest pose; true when newer than
  // the last one read.
  bool latest(ObjectPose& out) { return poses_.read(out); }
  LoopStats stats() const;
  // Ticks so far, cheaply, for the service watchdog (service_notify.hpp).
  std::uint64_t ticks() const { return counters_.ticks.load(std::memory_order_relaxed); }
  void stop();
  // Test only (`arkiosk run --test-stall-realtime-at`): the next tick hangs until stop(),
  // as a tick stuck in a bug would, so the service watchdog's test can see it starve.
  void stall_for_test() { stall_for_test_.store(true); }

 private:
  RealtimeLoop(const Manipulator& m, physics::CollisionWorld* w, const physics::Body& b, const Intrinsics& k,
               const LoopOptions& o);
  void tick(TimeNs due_ns);

  Manipulator manipulator_;
  physics::CollisionWorld* gravity_world_;
  physics::Body body_;
  Intrinsics intrinsics_;
  LoopOptions options_;
  SpscQueue<PointerSample> queue_;
  LatestValue<ObjectPose> poses_;
  std::optional<physics::Settler> settler_;  // the thread's own
  ObjectPose pose_;                          // the thread's own
  struct Counters {
    std::atomic<std::uint64_t> ticks{0}, samples{0}, dropped{0}, checked{0}, blocked{0}, grabs{0}, releases{0},
        settles{0}, settle_steps{0}, settle_failures{0};
    std::atomic<int> last_settle{0};
  } counters_;
  std::atomic<bool> stall_for_test_{false}, stopping_{false};
  std::unique_ptr<PeriodicThread> thread_;
};

// ---- A scene seen by host/physics -------------------------------------------------------
// A scene (render/scene.hpp) seen by host/physics: the virtual objects' meshes as test
// points and triangle meshes, the registered real objects as FCL models, and the depth
// map the depth-based test reads (a file, the scene's own, or the registered models'
// artificial depth map, rendered headless as in the paper's section 4.2). physics cannot
// use render, so the conversion lives here.

std::vector<physics::Vec3f> vertices_of(const render::Mesh& mesh);
physics::TriangleMesh triangle_mesh_of(const render::Mesh& mesh);
std::vector<physics::RealModel> real_models_of(const render::Scene& scene);
// The centre of mass of the mesh's volume (uniform density) when it encloses one, else
// its bounding box's centre: the lever of gravity's torque.
Vec3 centroid_of(const render::Mesh& mesh);

// The virtual object by name; the error lists the names there are.
Result<const render::SceneObject*> find_virtual(const render::Scene& scene, std::string_view name);

Result<physics::PointSet> point_set_of(const render::Mesh& mesh, physics::PointSet::Kind kind);

// The depth map from the scene's camera: `file` when given, else the scene's
// "depth_map", else the real objects' artificial one rendered on a headless GL context
// of its own (so call it from a thread with no other context current). `how` says which.
Result<DepthMap> scene_depth_map(const render::Scene& scene, const std::optional<std::filesystem::path>& file,
                                 std::string* how = nullptr);

// ---- Drops (paper, 6.2) -----------------------------------------------------------------
// What a falling object collides with: the depth map, or the registered real models (FCL).
enum class DropWorld { depth, model };
inline constexpr EnumName<DropWorld> kDropWorldNames[] = {
    {DropWorld::depth, "depth", "Depth map"},
    {DropWorld::model, "model", "Models"},
};
constexpr std::span<const EnumName<DropWorld>> enum_names(DropWorld) { return kDropWorldNames; }

struct DropRequest {
  std::string object;
  DropWorld world = DropWorld::depth;
  physics::PointSet::Kind points = physics::PointSet::Kind::hierarchy;  // the depth world's test points
  physics::DepthCollisionOptions collision;                             // the depth world's test
  physics::GravityOptions gravity;                                      // gravity_screen, steps, limits
  std::optional<Transform> T_world_start;  // default: the object's pose in the scene
};

struct DropOutcome {
  physics::SettleResult result;
  Transform T_world_start = Transform::Identity();
  Transform T_world_rest = Transform::Identity();
  std::array<Vec3, 3> contacts_world{};
  Vec3 gravity_world = Vec3::Zero();
  std::string world;        // what it settled against, for people
  std::size_t points = 0;   // test points (depth) or triangles (model)
};

// `depth` is the map from the scene's camera, needed for DropWorld::depth.
Result<DropOutcome> drop_object(const render::Scene& scene, const DropRequest& request, const DepthMap* depth);

nlohmann::json drop_json(const DropOutcome& outcome, const DropRequest& request);

// ---- The pointer moving one object, and a drop of the others -----------------------
// The real-time loop moving `object` over `depth` (seen from the scene's camera), with
// the depth test's `points` and `setup.collision`, falling along `gravity_screen` when let go.
struct Interaction {
  std::unique_ptr<physics::DepthCollider> collider;
  std::unique_ptr<physics::PointSet> points;
  std::unique_ptr<physics::DepthWorld> world;
  std::unique_ptr<RealtimeLoop> loop;
  Vec3 gravity_screen = Vec3::Zero();
};
Result<std::unique_ptr<Interaction>> start_interaction(const render::Scene& scene, const DepthMap& depth,
                                                       const render::SceneObject& object, const ManipulationSetup& setup,
                                                       physics::PointSet::Kind points, const Vec3& gravity_screen);

// Drop objects (paper, 6.2): `objects` (indices into the scene's virtual objects) let go
// from `starts`, settled one after another on a thread of its own against the depth map;
// the caller shows them where they come to rest. It looks at its cancel flag between
// objects, so destroying it waits for one object at most.
class DropJob {
 public:
  // `depth`: the scene's depth map, or none to render it here from `scene` (a tracked
  // real object has moved since the one the caller keeps).
  DropJob(render::Scene scene, std::optional<DepthMap> depth, DropRequest request, std::vector<std::size_t> objects,
          std::vector<Transform> starts);
  ~DropJob();
  DropJob(const DropJob&) = delete;
  DropJob& operator=(const DropJob&) = delete;

  bool done() const { return done_; }
  std::vector<std::pair<std::size_t, Transform>> rests() const;  // object index, resting pose
  std::vector<std::string> lines() const;                        // one per object, for the log
  nlohmann::json results() const;                                // drop_json() by object

 private:
  void run(render::Scene scene, std::optional<DepthMap> depth, DropRequest request, std::vector<std::size_t> objects,
           std::vector<Transform> starts);

  mutable std::mutex mutex_;
  std::vector<std::pair<std::size_t, Transform>> rests_;
  std::vector<std::string> lines_;
  nlohmann::json results_ = nlohmann::json::object();
  std::atomic<bool> cancel_{false}, done_{false};
  std::thread thread_;  // last: it starts once the members above exist
};

// ======================================================================================
// Motion to photon: the pointer's object where it will be when the frame is on screen.
//
// The loop's object pose is for its newest pointer sample (ObjectPose::sample_t_ns); a
// frame shows it some milliseconds later. While the object is held and moves freely it
// follows the pointer rigidly, so its pose at `at_ns` is the pointer's motion since that
// sample (the tracker's 1 kHz history, predicted at constant velocity up to
// max_ahead_ns) applied to it. A blocked, falling or resting object, or a pointer the
// history cannot place, is shown where the loop has it.
Transform predict_object_pose(const ObjectPose& pose, const tracker::PoseHistory& pointer,
                              const Transform& T_world_tracker, TimeNs at_ns, TimeNs max_ahead_ns = 50'000'000);

// When a frame whose pose is sampled now will be on screen: now plus the median of the
// last frames' time from their pose sample to their presentation (0 before the first).
class PresentationEstimate {
 public:
  TimeNs at(TimeNs sampled_ns) const;
  void presented(TimeNs sampled_ns, TimeNs presented_ns);

 private:
  std::array<TimeNs, 15> recent_{};
  std::size_t count_ = 0, next_ = 0;
};

}  // namespace arkiosk::control
