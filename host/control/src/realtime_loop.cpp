#include "arkiosk/control/control.hpp"

#include <chrono>
#include <thread>

#include "arkiosk/core/test_hooks.hpp"

namespace arkiosk::control {

PointerSample pointer_sample_of(const tracker::PoseReport& report, TimeNs t_ns) {
  const auto& p = report.receivers[static_cast<std::size_t>(tracker::Receiver::pointer)];
  return pointer_sample(t_ns, p.valid && !p.out_of_range, report.pointer_button, p.T_tracker_receiver);
}

Result<std::unique_ptr<RealtimeLoop>> RealtimeLoop::start(const Manipulator& manipulator,
                                                          physics::CollisionWorld* gravity_world,
                                                          const physics::Body& body, const LoopOptions& options) {
  const Intrinsics& intrinsics = manipulator.collider().intrinsics();
  if (options.settle_on_release) {
    if (!gravity_world) return fail(Errc::invalid_argument, "real-time loop: settling on release needs a world");
    // What a release will ask of gravity, checked now (options, body, intrinsics) so
    // that the tick never meets an error.
    auto trial = physics::Settler::create(*gravity_world, body, manipulator.T_camera_object(), intrinsics,
                                          options.gravity);
    if (!trial) return tl::unexpected(Error{trial.error().code, "real-time loop: " + trial.error().message});
  }
  if (options.queue_capacity == 0 || options.queue_capacity > (1u << 20))
    return fail(Errc::invalid_argument, "real-time loop: the queue holds 1 to 1048576 samples");
  std::unique_ptr<RealtimeLoop> loop(new RealtimeLoop(manipulator, gravity_world, body, intrinsics, options));
  RealtimeLoop* self = loop.get();
  auto thread = PeriodicThread::start(options.periodic, [self](TimeNs due) { self->tick(due); });
  if (!thread) return tl::unexpected(thread.error());
  loop->thread_ = std::move(*thread);
  return loop;
}

RealtimeLoop::RealtimeLoop(const Manipulator& m, physics::CollisionWorld* w, const physics::Body& b,
                           const Intrinsics& k, const LoopOptions& o)
    : manipulator_(m), gravity_world_(w), body_(b), intrinsics_(k), options_(o), queue_(o.queue_capacity) {
  pose_.T_world_object = PackedPose::of(manipulator_.T_world_object());
  poses_.publish(pose_);
}

RealtimeLoop::~RealtimeLoop() { stop(); }

void RealtimeLoop::stop() {
  stopping_.store(true);
  if (thread_) thread_->stop();
}

bool RealtimeLoop::offer(const PointerSample& sample) {
  if (queue_.push(sample)) return true;
  counters_.dropped.fetch_add(1, std::memory_order_relaxed);
  return false;
}

void RealtimeLoop::tick(TimeNs) {
  constexpr auto relaxed = std::memory_order_relaxed;
  if (kTestHooks && stall_for_test_.load(relaxed)) [[unlikely]] {
    while (!stopping_.load()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    return;
  }
  PointerSample s;
  while (queue_.pop(s)) {
    const ManipulationStep step = manipulator_.update(s);
    pose_.samples++;
    pose_.sample_t_ns = s.t_ns;
    counters_.samples.fetch_add(1, relaxed);
    if (step.grabbed) {
      settler_.reset();  // caught while falling
      pose_.settling = false;
      counters_.grabs.fetch_add(1, relaxed);
    }
    if (step.checked) {
      counters_.checked.fetch_add(1, relaxed);
      pose_.blocked = step.blocked;
      if (step.blocked) counters_.blocked.fetch_add(1, relaxed);
    }
    if (step.released) {
      counters_.releases.fetch_add(1, relaxed);
      pose_.blocked = false;
      if (options_.settle_on_release) {
        auto settler = physics::Settler::create(*gravity_world_, body_, manipulator_.T_camera_object(), intrinsics_,
                                                options_.gravity);
        if (settler) {
          settler_.emplace(*settler);
        } else {
          counters_.settle_failures.fetch_add(1, relaxed);  // a pose start() could not foresee (not finite)
        }
      }
    }
  }
  if (settler_ && !manipulator_.held()) {
    settler_->step();
    counters_.settle_steps.fetch_add(1, relaxed);
    manipulator_.place(manipulator_.setup().T_world_camera * settler_->result().T_camera_object);
    if (settler_->done()) {
      pose_.settled = settler_->result().stop;
      counters_.last_settle.store(static_cast<int>(pose_.settled), relaxed);
      counters_.settles.fetch_add(1, relaxed);
      settler_.reset();
    }
  }
  pose_.settling = settler_.has_value();
  pose_.held = manipulator_.held();
  pose_.tick = counters_.ticks.fetch_add(1, relaxed) + 1;
  pose_.T_world_object = PackedPose::of(manipulator_.T_world_object());
  poses_.publish(pose_);
}

LoopStats RealtimeLoop::stats() const {
  constexpr auto relaxed = std::memory_order_relaxed;
  LoopStats s;
  s.ticks = counters_.ticks.load(relaxed);
  s.samples = counters_.samples.load(relaxed);
  s.dropped = counters_.dropped.load(relaxed);
  s.checked = counters_.checked.load(relaxed);
  s.blocked = counters_.blocked.load(relaxed);
  s.grabs = counters_.grabs.load(relaxed);
  s.releases = counters_.releases.load(relaxed);
  s.settles = counters_.settles.load(relaxed);
  s.settle_steps = counters_.settle_steps.load(relaxed);
  s.settle_failures = counters_.settle_failures.load(relaxed);
  s.last_settle = static_cast<physics::SettleStop>(counters_.last_settle.load(relaxed));
  if (thread_) {
    s.jitter = thread_->jitter();
    s.scheduling = thread_->scheduling();
  }
  return s;
}

}  // namespace arkiosk::control
