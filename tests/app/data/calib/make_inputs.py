#!/usr/bin/env python3
"""Writes the synthetic calibration inputs that tests/app/cli_test.sh feeds to the
calibration verbs. Every file comes from known truth, stated here, so the test can
check the verbs' answers against it. Run from this folder: python3 make_inputs.py"""
import math
import random

random.seed(1995)

# The camera: fx, fy, cx, cy (pixels), no distortion, 640x480.
FX, FY, CX, CY = 812.0, 790.0, 331.5, 247.25


def quat_mul(a, b):
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw)


def rotate(q, v):
    w, x, y, z = quat_mul(quat_mul(q, (0.0, *v)), (q[0], -q[1], -q[2], -q[3]))
    return (x, y, z)


def axis_angle(axis, deg):
    n = math.sqrt(sum(a * a for a in axis))
    s = math.sin(math.radians(deg) / 2)
    return (math.cos(math.radians(deg) / 2), *(a / n * s for a in axis))


def add(a, b):
    return tuple(x + y for x, y in zip(a, b))


def sub(a, b):
    return tuple(x - y for x, y in zip(a, b))


# World -> camera for the single-view rig: the camera looks into a box corner.
Q_CAMERA_WORLD = quat_mul(axis_angle((1, 0, 0), -125), axis_angle((0, 0, 1), 45))
T_CAMERA_WORLD = (0.0, 0.0, 1.5)


def project(p_world):
    x, y, z = add(rotate(Q_CAMERA_WORLD, p_world), T_CAMERA_WORLD)
    return FX * x / z + CX, FY * y / z + CY


def write(name, header, rows):
    with open(name, "w") as f:
        f.write(header)
        for r in rows:
            f.write(" ".join(f"{v:.6f}" for v in r) + "\n")


# 1. The paper's single view: three 12x12 grids (3 cm pitch), 0.3 px noise.
rig = []
for a in range(1, 13):
    for b in range(1, 13):
        rig += [(0.03 * a, 0.03 * b, 0.0), (0.03 * a, 0.0, 0.03 * b), (0.0, 0.03 * a, 0.03 * b)]
rows = []
for p in rig:
    u, v = project(p)
    assert 0 < u < 640 and 0 < v < 480, (p, u, v)
    rows.append((*p, v + random.gauss(0, 0.3), u + random.gauss(0, 0.3)))
write("rig_points.txt", f"# x y z (m) row col; camera fx {FX} fy {FY} cx {CX} cy {CY}, 0.3 px noise\n", rows)
write("coplanar_points.txt", "# x y z row col: one plane only, which one view cannot calibrate\n",
      [r for r in rows if r[2] == 0.0])

# 2. Landmark registration: model -> world by a known pose, 0.2 mm noise.
Q_WORLD_MODEL = axis_angle((1, 2, 3), 40)
T_WORLD_MODEL = (0.5, -0.2, 0.8)
model = [(0, 0, 0), (0.2, 0, 0), (0, 0.15, 0), (0, 0, 0.1), (0.18, 0.14, 0.02), (0.05, 0.12, 0.09)]
world = [add(rotate(Q_WORLD_MODEL, p), T_WORLD_MODEL) for p in model]
world = [tuple(c + random.gauss(0, 0.0002) for c in w) for w in world]
write("model.txt", "# landmarks in the model's frame, m\n", model)
write("world.txt", f"# the same landmarks in the world, m: T_world_model = rotation 40 deg about (1,2,3), translation {T_WORLD_MODEL}\n", world)
write("targets.txt", "# points of interest in the model's frame, m\n", [(0.1, 0.07, 0.04), (0.4, 0.3, 0.2)])
write("collinear_model.txt", "# landmarks on one line\n", [(0, 0, 0), (0.1, 0, 0), (0.2, 0, 0), (0.3, 0, 0)])

# 3. Image registration: the model seen by the camera at 0.7 m, 0.2 px noise ('row col').
Q_CAMERA_MODEL = axis_angle((0.3, 1, 0.2), 25)
T_CAMERA_MODEL = (-0.05, 0.02, 0.7)
pixels = []
for p in model:
    x, y, z = add(rotate(Q_CAMERA_MODEL, p), T_CAMERA_MODEL)
    pixels.append((FY * y / z + CY + random.gauss(0, 0.2), FX * x / z + CX + random.gauss(0, 0.2)))
write("pixels.txt", f"# row col of the model's landmarks; T_camera_model = 25 deg about (0.3,1,0.2), {T_CAMERA_MODEL}\n", pixels)
with open("intrinsics.json", "w") as f:
    f.write(f'{{"fx": {FX}, "fy": {FY}, "cx": {CX}, "cy": {CY}, "width": 640, "height": 480}}\n')

# 4. Tracker to world: the pointer (tip as calibrated from tests/data/pivot, mm) touches
# four world landmarks; T_world_tracker = 30 deg about z, then (0.3, 0.1, -0.4) m.
TIP_MM = (-17.7799, 1.1113, -156.8653)
Q_WORLD_TRACKER = axis_angle((0, 0, 1), 30)
T_WORLD_TRACKER = (0.3, 0.1, -0.4)
landmarks = [(0, 0, 0), (0.6, 0, 0), (0, 0.5, 0), (0.1, 0.2, 0.3)]
inverse = (Q_WORLD_TRACKER[0], -Q_WORLD_TRACKER[1], -Q_WORLD_TRACKER[2], -Q_WORLD_TRACKER[3])
touches = []
for i, w in enumerate(landmarks):
    tip_tracker_mm = tuple(1000 * c for c in rotate(inverse, sub(w, T_WORLD_TRACKER)))
    q = axis_angle((1, i, 2), 20 + 15 * i)
    t = sub(tip_tracker_mm, rotate(q, TIP_MM))
    touches.append((*t, q[1], q[2], q[3], q[0]))
write("touches.txt", "# pointer poses at each touch: x y z (mm) qx qy qz qw\n", touches)
write("world_landmarks.txt", "# the touched landmarks in the world, m; T_world_tracker = 30 deg about z, (0.3, 0.1, -0.4) m\n", landmarks)

# 5. The camera mount: the rig's camera (section 1) carries a receiver with
# T_receiver_camera = 10 deg about x, (0.02, -0.03, 0.05) m; its pose in the tracker at
# that view, in metres: T_tracker_receiver = T_world_tracker^-1 T_world_camera T_receiver_camera^-1.
def inv(T):
    q, t = T
    qi = (q[0], -q[1], -q[2], -q[3])
    return (qi, tuple(-c for c in rotate(qi, t)))


def compose(A, B):
    return (quat_mul(A[0], B[0]), add(rotate(A[0], B[1]), A[1]))


T_RECEIVER_CAMERA = (axis_angle((1, 0, 0), 10), (0.02, -0.03, 0.05))
world_camera = inv((Q_CAMERA_WORLD, T_CAMERA_WORLD))
q, t = compose(compose(inv((Q_WORLD_TRACKER, T_WORLD_TRACKER)), world_camera), inv(T_RECEIVER_CAMERA))
write("camera_receiver_pose.txt", "# the camera receiver's pose at the rig view: x y z (m) qx qy qz qw; "
      "T_receiver_camera = 10 deg about x, (0.02, -0.03, 0.05) m\n", [(*t, q[1], q[2], q[3], q[0])])

# 6. Picks assigned to the wrong points: the rig of section 1 with the pixels of 4
# pairs of rows swapped. The fit still converges, and fails the 1 px RMS gate.
swapped = [list(r) for r in rows]
for i in range(0, 8, 2):
    swapped[i][3:], swapped[i + 200][3:] = swapped[i + 200][3:], swapped[i][3:]
write("rig_points_mismatched.txt", "# rig_points.txt with 4 pairs of picks swapped\n", swapped)
