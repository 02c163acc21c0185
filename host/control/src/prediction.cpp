// Motion to photon (control/control.hpp): the pointer's object predicted to the moment
// its frame is on screen.
#include <algorithm>

#include "arkiosk/control/control.hpp"

namespace arkiosk::control {

Transform predict_object_pose(const ObjectPose& pose, const tracker::PoseHistory& pointer,
                              const Transform& T_world_tracker, TimeNs at_ns, TimeNs max_ahead_ns) {
  const Transform shown = pose.T_world_object.transform();
  if (!pose.held || pose.blocked || pose.settling || pose.sample_t_ns <= 0 || at_ns <= pose.sample_t_ns)
    return shown;
  const auto then = pointer.pose_at(pose.sample_t_ns);
  if (!then) return shown;
  // The history interpolates inside its samples and predicts past the newest.
  auto later = pointer.pose_at(at_ns);
  if (!later) later = pointer.predict(at_ns, max_ahead_ns);
  if (!later) return shown;
  // The pointer's motion from the sample to `at_ns`, in the world, carries the object.
  const Transform motion = T_world_tracker * *later * then->inverse() * T_world_tracker.inverse();
  return motion * shown;
}

TimeNs PresentationEstimate::at(TimeNs sampled_ns) const {
  if (count_ == 0) return sampled_ns;
  std::array<TimeNs, 15> sorted = recent_;
  std::sort(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(count_));
  return sampled_ns + sorted[count_ / 2];
}

void PresentationEstimate::presented(TimeNs sampled_ns, TimeNs presented_ns) {
  recent_[next_] = std::max<TimeNs>(0, presented_ns - sampled_ns);
  next_ = (next_ + 1) % recent_.size();
  count_ = std::min(count_ + 1, recent_.size());
}

}  // namespace arkiosk::control
