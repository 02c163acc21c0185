#pragma once
// Scripted motions for the emulated tracker, in SI units, and their conversion to
// the wire's fixed point.
#include "arkiosk/core/transform.hpp"
#include "arkiosk/hil/tracker_emulator.hpp"

namespace arkiosk::hil {

struct ReceiverPoses {
  Transform camera, object, pointer;  // T_tracker_receiver of each
  bool pointer_button = false;
};

// The demo scene: the camera circles slowly, the object stands on the table, and the
// pointer pivots about a fixed tip point (0.10, 0.05, 0.80) m, 15 cm from its receiver.
ReceiverPoses pivot_demo(double t_s);
inline const Vec3 kPivotDemoTip(0.10, 0.05, 0.80);
inline const Vec3 kPivotDemoTipOffset(0.0, 0.0, 0.15);

// A sample in wire units: positions rounded to 10 um, quaternions to Q14 with w >= 0.
akt_receiver_sample to_wire(const Transform& T_tracker_receiver);

// A Motion for the emulator from a function of time returning receiver poses.
template <class PoseFunction>
Motion motion_from(PoseFunction poses) {
  return [poses](double t, akt_receiver_sample* samples, std::uint8_t* buttons) {
    const ReceiverPoses p = poses(t);
    samples[AKT_RECEIVER_CAMERA] = to_wire(p.camera);
    samples[AKT_RECEIVER_OBJECT] = to_wire(p.object);
    samples[AKT_RECEIVER_POINTER] = to_wire(p.pointer);
    *buttons = p.pointer_button ? AKT_BUTTON_POINTER : 0;
  };
}

}  // namespace arkiosk::hil
