#include "arkiosk/hil/motions.hpp"

#include <cmath>

namespace arkiosk::hil {

ReceiverPoses pivot_demo(double t) {
  ReceiverPoses out;
  const double a = 0.5 * t;
  out.camera = make_transform(Quat(Eigen::AngleAxisd(a, Vec3::UnitY())),
                              Vec3(0.5 * std::cos(a), 0.3, 0.5 * std::sin(a)));
  out.object = make_transform(Quat(Eigen::AngleAxisd(0.3, Vec3::UnitZ())), Vec3(0.2, 0.0, 1.0));
  const Quat r = Quat(Eigen::AngleAxisd(0.5 * std::sin(2.0 * t), Vec3::UnitX())) *
                 Quat(Eigen::AngleAxisd(0.5 * std::cos(1.3 * t), Vec3::UnitY()));
  out.pointer = make_transform(r, kPivotDemoTip - r * kPivotDemoTipOffset);
  out.pointer_button = std::fmod(t, 1.0) < 0.5;
  return out;
}

akt_receiver_sample to_wire(const Transform& T) {
  akt_receiver_sample s{};
  for (int axis = 0; axis < 3; ++axis)
    s.position[axis] = static_cast<std::int32_t>(std::lround(T.translation()[axis] / 1e-5));
  Quat q(T.linear());
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  const double c[4] = {q.w(), q.x(), q.y(), q.z()};
  for (int i = 0; i < 4; ++i) s.quat[i] = static_cast<std::int16_t>(std::lround(c[i] * AKT_QUAT_ONE));
  s.valid = true;
  return s;
}

}  // namespace arkiosk::hil
