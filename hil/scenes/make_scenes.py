#!/usr/bin/env python3
"""Writes the paper's real worlds as arkiosk scene files (table.json, doorway.json,
wall.json) from simple boxes and spheres. The world frame has z up and the floor at
z = 0; metres. Run it again after an edit: the JSON files are its output, kept in git
so that nothing is generated at build time.

  table    Fig. 4.1 (registration), 5.1 (two chairs behind a real table), 6.2 (drops)
  doorway  Fig. 5.2 (a sofa through a real doorway, depth-based)
  wall     Fig. 6.1 (a lamp carried into a real wall)
"""
import json
import math
import os

HERE = os.path.dirname(os.path.abspath(__file__))


def quat_from_matrix(m):
    """(w, x, y, z) of a rotation matrix given as rows."""
    t = m[0][0] + m[1][1] + m[2][2]
    if t > 0:
        s = math.sqrt(t + 1.0) * 2
        return [0.25 * s, (m[2][1] - m[1][2]) / s, (m[0][2] - m[2][0]) / s, (m[1][0] - m[0][1]) / s]
    i = max(range(3), key=lambda k: m[k][k])
    j, k = (i + 1) % 3, (i + 2) % 3
    s = math.sqrt(1.0 + m[i][i] - m[j][j] - m[k][k]) * 2
    q = [0.0] * 4
    q[0] = (m[k][j] - m[j][k]) / s
    q[1 + i] = 0.25 * s
    q[1 + j] = (m[j][i] + m[i][j]) / s
    q[1 + k] = (m[k][i] + m[i][k]) / s
    return q


def pose(at, yaw_deg=0.0):
    """An object standing on the floor at `at`, turned about z."""
    h = math.radians(yaw_deg) / 2
    return {"translation_m": list(at), "quaternion_wxyz": [round(math.cos(h), 6), 0, 0, round(math.sin(h), 6)]}


def camera_pose(at, tilt_down_deg):
    """The camera (x right, y down, z forward) looking along world +y, tilted down."""
    c, s = math.cos(math.radians(tilt_down_deg)), math.sin(math.radians(tilt_down_deg))
    x, y, z = [1, 0, 0], [0, -s, -c], [0, c, -s]  # camera axes in the world
    m = [[x[r], y[r], z[r]] for r in range(3)]
    return {"translation_m": list(at), "quaternion_wxyz": [round(v, 6) for v in quat_from_matrix(m)]}


def box(size, at):
    return {"box": list(size), "at": list(at)}


CAMERA = {"fx": 1000, "fy": 1000, "cx": 639.5, "cy": 359.5, "width": 1280, "height": 720}

FLOOR = {"name": "floor", "mesh": {"box": [8, 8, 0.02]}, "pose_in_world": pose([0, 1, -0.01]),
         "colour": [0.78, 0.74, 0.68], "material": "tiles"}


def room_wall(name, y):
    return {"name": name, "mesh": {"box": [8, 0.1, 3.0]}, "pose_in_world": pose([0, y, 1.5]),
            "colour": [0.86, 0.84, 0.79], "material": "plaster"}


def table():  # 1.6 x 0.9 top at 0.75 m on four legs
    parts = [box([1.6, 0.9, 0.04], [0, 0, 0.73])]
    parts += [box([0.06, 0.06, 0.71], [sx * 0.74, sy * 0.39, 0.355]) for sx in (-1, 1) for sy in (-1, 1)]
    return {"parts": parts}


def chair():  # seat at 0.45 m, back to 0.95 m
    parts = [box([0.45, 0.45, 0.04], [0, 0, 0.45]), box([0.45, 0.04, 0.5], [0, 0.205, 0.72])]
    parts += [box([0.04, 0.04, 0.43], [sx * 0.2, sy * 0.2, 0.215]) for sx in (-1, 1) for sy in (-1, 1)]
    return {"parts": parts}


def sofa():  # 2.0 m wide, seat at 0.45 m
    return {"parts": [box([2.0, 0.9, 0.45], [0, 0, 0.225]), box([2.0, 0.2, 0.5], [0, 0.35, 0.7]),
                      box([0.2, 0.9, 0.2], [-0.9, 0, 0.55]), box([0.2, 0.9, 0.2], [0.9, 0, 0.55])]}


def lamp():  # a floor lamp 1.6 m tall
    return {"parts": [box([0.3, 0.3, 0.03], [0, 0, 0.015]), box([0.03, 0.03, 1.4], [0, 0, 0.73]),
                      {"sphere": 0.18, "at": [0, 0, 1.5]}]}


def doorway_wall(y, width=1.0, height=2.1):  # 6 m of wall with a doorway in the middle
    side = (6.0 - width) / 2
    return {"parts": [box([side, 0.15, 3.0], [-(width + side) / 2, 0, 1.5]),
                      box([side, 0.15, 3.0], [(width + side) / 2, 0, 1.5]),
                      box([width, 0.15, 3.0 - height], [0, 0, height + (3.0 - height) / 2])]}


# --- the tracker rig: where the transmitter is bolted in the room, and where the camera
# sits on its receiver. The emulated camera moves with the camera receiver of the
# scene's trajectory; the transmitter is placed so that at t = 0 the camera is at the
# scene's camera pose.

def quat_mul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return [w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2]


def quat_rotate(q, v):
    w, x, y, z = quat_mul(quat_mul(q, [0.0] + list(v)), [q[0], -q[1], -q[2], -q[3]])
    return [x, y, z]


def normalised(q):
    n = math.sqrt(sum(c * c for c in q))
    return [c / n for c in q]


def compose(a, b):
    """(q, t) of a * b for poses given as (quaternion wxyz, translation)."""
    qa, ta = a
    qb, tb = b
    return quat_mul(qa, qb), [p + r for p, r in zip(quat_rotate(qa, tb), ta)]


def inverse(a):
    q, t = a
    qi = [q[0], -q[1], -q[2], -q[3]]
    return qi, [-c for c in quat_rotate(qi, t)]


def as_json(a):
    q, t = a
    return {"translation_m": [round(c, 6) for c in t], "quaternion_wxyz": [round(c, 6) for c in q]}


# A camera 3 cm to the side of and 4 cm below its receiver, tilted 2 degrees: not the
# identity, so that a wrong hand-eye transform shows.
CAMERA_IN_RECEIVER = (normalised([math.cos(math.radians(1)), math.sin(math.radians(1)), 0, 0]),
                      [0.03, 0.04, 0.01])


def camera_receiver_at_start(trajectory_file):
    with open(os.path.join(HERE, trajectory_file)) as f:
        camera = json.load(f)["camera"]
    key = camera["keys"][0] if camera["type"] == "keyframes" else camera
    return normalised(key["quaternion"]), key["position"]


def rig(camera_in_world, trajectory_file):
    world_camera = (camera_in_world["quaternion_wxyz"], camera_in_world["translation_m"])
    tracker_receiver = camera_receiver_at_start(trajectory_file)
    world_tracker = compose(compose(world_camera, inverse(CAMERA_IN_RECEIVER)), inverse(tracker_receiver))
    return {"tracker_in_world": as_json(world_tracker), "camera_in_receiver": as_json(CAMERA_IN_RECEIVER),
            "trajectory": trajectory_file}


def scene(name, figure, camera_at, tilt, real, virtual, landmarks, trajectories):
    camera_in_world = camera_pose(camera_at, tilt)
    return {"arkiosk_scene": 1,
            "about": f"{name}: the paper's {figure}; written by hil/scenes/make_scenes.py",
            "camera": dict(CAMERA, pose_in_world=camera_in_world),
            "rig": rig(camera_in_world, next(iter(trajectories.values()))),
            "clip": {"near_m": 0.1, "far_m": 20},
            "real": real, "virtual": virtual,
            "landmarks": landmarks, "trajectories": trajectories}


def write(name, doc):
    with open(os.path.join(HERE, name + ".json"), "w") as f:
        json.dump(doc, f, indent=1)
        f.write("\n")


table_at = [0, 0.6, 0]
corners = [[table_at[0] + sx * 0.8, table_at[1] + sy * 0.45, 0.75] for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
write("table", scene(
    "table", "Fig. 4.1, 5.1 and 6.2", [0.3, -2.6, 1.55], 18,
    real=[FLOOR, room_wall("back wall", 3.0),
          {"name": "table", "mesh": table(), "pose_in_world": pose(table_at), "colour": [0.55, 0.36, 0.2],
           "material": "wood"}],
    virtual=[{"name": "chair 1", "mesh": chair(), "pose_in_world": pose([-0.45, 1.35, 0], 180),
              "colour": [0.25, 0.4, 0.7], "material": "fabric"},
             {"name": "chair 2", "mesh": chair(), "pose_in_world": pose([0.5, 1.3, 0], 170),
              "colour": [0.25, 0.4, 0.7], "material": "fabric"},
             {"name": "block", "mesh": {"box": [0.12, 0.12, 0.12]}, "pose_in_world": pose([-0.4, 0.5, 1.3], 20),
              "colour": [0.9, 0.2, 0.15]},
             {"name": "ball", "mesh": {"sphere": 0.07}, "pose_in_world": pose([0.05, 0.65, 1.45]),
              "colour": [0.95, 0.8, 0.1]},
             {"name": "bottle", "mesh": {"box": [0.07, 0.07, 0.22]}, "pose_in_world": pose([0.45, 0.55, 1.2], 40),
              "colour": [0.2, 0.7, 0.3]}],
    landmarks=[{"name": f"table top corner {i + 1}", "world": c} for i, c in enumerate(corners)],
    trajectories={"pointer": "../trajectories/pivot-calibration.json"}))

write("doorway", scene(
    "doorway", "Fig. 5.2", [0.4, -2.8, 1.5], 10,
    real=[FLOOR, {"name": "wall with a doorway", "mesh": doorway_wall(0), "pose_in_world": pose([0, 1.2, 0]),
                  "colour": [0.86, 0.84, 0.79], "material": "plaster"},
          room_wall("far wall", 4.5)],
    virtual=[{"name": "sofa", "mesh": sofa(), "pose_in_world": pose([0.1, 1.25, 0], 90),
              "colour": [0.6, 0.25, 0.3], "material": "fabric"}],
    landmarks=[{"name": "doorway bottom left", "world": [-0.5, 1.125, 0]},
               {"name": "doorway bottom right", "world": [0.5, 1.125, 0]},
               {"name": "doorway top left", "world": [-0.5, 1.125, 2.1]},
               {"name": "doorway top right", "world": [0.5, 1.125, 2.1]}],
    trajectories={"object": "../trajectories/carry-object.json"}))

write("wall", scene(
    "wall", "Fig. 6.1", [0.0, -2.2, 1.4], 12,
    real=[FLOOR, room_wall("wall", 1.6)],
    virtual=[{"name": "lamp", "mesh": lamp(), "pose_in_world": pose([0.3, 1.0, 0]), "colour": [0.85, 0.75, 0.5]}],
    landmarks=[{"name": "wall mark left", "world": [-1.0, 1.55, 1.0]},
               {"name": "wall mark right", "world": [1.0, 1.55, 1.0]},
               {"name": "wall mark top", "world": [0.0, 1.55, 2.0]}],
    trajectories={"object": "../trajectories/carry-object.json"}))


# --- the demo's motions (`arkiosk demo`): the camera held still at its receiver's start
# pose (so the rig above still holds), and for Fig. 6.1 the pointer carrying the lamp
# into the wall. Poses are the receivers' in the tracker's frame; the pointer receiver
# keeps the tracker's orientation, its tip DEMO_TIP below it along z (what the demo's
# pointer calibration says).
DEMO_TIP = [0.0, 0.0, 0.15]


def write_trajectory(name, doc):
    with open(os.path.join(HERE, "..", "trajectories", name), "w") as f:
        json.dump(doc, f, indent=1)
        f.write("\n")


def look_at(eye, target):
    """The camera (x right, y down, z forward) at eye, looking at target, its x level."""
    f = [t - e for t, e in zip(target, eye)]
    n = math.sqrt(sum(c * c for c in f))
    f = [c / n for c in f]
    r = [f[1], -f[0], 0.0]  # f x (0, 0, 1)
    n = math.sqrt(sum(c * c for c in r))
    r = [c / n for c in r]
    d = [f[1] * r[2] - f[2] * r[1], f[2] * r[0] - f[0] * r[2], f[0] * r[1] - f[1] * r[0]]  # f x r
    m = [[r[i], d[i], f[i]] for i in range(3)]
    return normalised(quat_from_matrix(m)), list(eye)


def still_camera_at(scene_doc, eye, target):
    """The static camera-receiver key (tracker frame) that puts the scene's rig camera at eye."""
    rig_doc = scene_doc["rig"]
    world_tracker = (rig_doc["tracker_in_world"]["quaternion_wxyz"], rig_doc["tracker_in_world"]["translation_m"])
    receiver_camera = (rig_doc["camera_in_receiver"]["quaternion_wxyz"], rig_doc["camera_in_receiver"]["translation_m"])
    q, p = compose(compose(inverse(world_tracker), look_at(eye, target)), inverse(receiver_camera))
    q = normalised(q)
    return {"type": "static", "position": [round(c, 6) for c in p], "quaternion": [round(c, 6) for c in q]}


def demo_trajectories():
    with open(os.path.join(HERE, "doorway.json")) as f:
        doorway = json.load(f)
    with open(os.path.join(HERE, "wall.json")) as f:
        wall = json.load(f)
    # Fig. 5.2 seen from the front left and above, so that the doorway's right jamb hides
    # the part of the sofa already through it.
    write_trajectory("still-doorway.json", {
        "format": "arkiosk-trajectory", "version": 1,
        "about": "Fig. 5.2: the camera held still, front left of the doorway; written by hil/scenes/make_scenes.py",
        "camera": still_camera_at(doorway, [-1.5, -1.6, 2.0], [0.2, 1.4, 0.6]),
        "object": {"type": "static", "position": [0.2, 0.0, 1.0], "quaternion": [1, 0, 0, 0]},
        "pointer": {"type": "static", "position": [0.5, 0.0, 0.5], "quaternion": [1, 0, 0, 0]}})
    rig_pose = wall["rig"]["tracker_in_world"]
    tracker_world = inverse((rig_pose["quaternion_wxyz"], rig_pose["translation_m"]))
    lamp_at = wall["virtual"][0]["pose_in_world"]["translation_m"]
    grab = [lamp_at[0], lamp_at[1], lamp_at[2] + 0.8]  # the lamp's pole
    t0 = 5.0  # the appliance is up well before (sanitizer builds included)
    path = [(0.0, grab), (t0, grab), (t0 + 0.2, [grab[0], grab[1], grab[2] + 0.05]),
            (t0 + 2.2, [grab[0], grab[1] + 0.6, grab[2] + 0.05]), (t0 + 4.0, [grab[0], grab[1] + 0.6, grab[2] + 0.05])]
    keys = []
    for t, tip_world in path:
        tip = quat_rotate(tracker_world[0], tip_world)
        tip = [a + b for a, b in zip(tip, tracker_world[1])]
        receiver = [a - b for a, b in zip(tip, DEMO_TIP)]
        keys.append({"t": t, "position": [round(c, 6) for c in receiver], "quaternion": [1, 0, 0, 0]})
    # Fig. 6.1 from the side, so that the lamp is seen against the wall it cannot enter.
    write_trajectory("carry-lamp.json", {
        "format": "arkiosk-trajectory", "version": 1,
        "about": ("Fig. 6.1: the pointer grabs the lamp by its pole at 5 s, lifts it 5 cm and carries it 0.6 m toward "
                  "the wall (which stops it after 0.37 m), and lets go at 7.5 s; the camera still, to the side. Tip "
                  f"{DEMO_TIP} m in the pointer receiver. Written by hil/scenes/make_scenes.py"),
        "camera": still_camera_at(wall, [-2.4, -0.6, 1.7], [0.3, 1.3, 0.9]),
        "object": {"type": "static", "position": [0.2, 0.0, 1.0], "quaternion": [1, 0, 0, 0]},
        "pointer": {"type": "keyframes", "keys": keys},
        "button": [[t0, t0 + 2.5]]})


def axis_angle(axis, deg):
    n = math.sqrt(sum(c * c for c in axis))
    h = math.radians(deg) / 2
    return [math.cos(h)] + [math.sin(h) * c / n for c in axis]


def registration_trajectory():
    """The registration flow through `arkiosk run` (hil/scenarios/field_registration.sh):
    the pointer's tip held on each of the table's landmarks in turn, 3.5 s each at another
    angle, the camera and the object receiver where pivot-calibration.json has them. The
    scenario presses its buttons on this trajectory's clock (its button script's "clock":
    "emulator"), OK in the middle of each hold; the first hold starts late enough for a
    slow start of the appliance (1-2 s here, about 5 s beside a heavy neighbour) to open
    its buttons and the menu to be walked to the flow before it."""
    with open(os.path.join(HERE, "table.json")) as f:
        table_doc = json.load(f)
    with open(os.path.join(HERE, "..", "trajectories", "pivot-calibration.json")) as f:
        pivot = json.load(f)
    rig_pose = table_doc["rig"]["tracker_in_world"]
    tracker_world = inverse((rig_pose["quaternion_wxyz"], rig_pose["translation_m"]))
    keys = []
    for i, landmark in enumerate(table_doc["landmarks"]):
        q = normalised(quat_mul(axis_angle([0, 0, 1], 40.0 * i), axis_angle([1, 0, 0], 15.0 + 8.0 * i)))
        tip = compose(tracker_world, ([1, 0, 0, 0], landmark["world"]))[1]
        receiver = [a - b for a, b in zip(tip, quat_rotate(q, DEMO_TIP))]
        hold = {"position": [round(c, 6) for c in receiver], "quaternion": [round(c, 6) for c in q]}
        t = REGISTRATION_FIRST_TOUCH_S + REGISTRATION_TOUCH_EVERY_S * i
        keys += [dict(hold, t=t), dict(hold, t=t + REGISTRATION_HOLD_S)]
    keys.insert(0, dict(keys[0], t=0.0))
    write_trajectory("register-table.json", {
        "format": "arkiosk-trajectory", "version": 1,
        "about": ("The registration flow: the pointer's tip (DEMO_TIP, 0.15 m along z) held "
                  f"{REGISTRATION_HOLD_S} s on each of the table "
                  f"scene's {len(table_doc['landmarks'])} landmarks, from {REGISTRATION_FIRST_TOUCH_S} s every "
                  f"{REGISTRATION_TOUCH_EVERY_S} s. Written by hil/scenes/make_scenes.py"),
        "camera": pivot["camera"], "object": pivot["object"],
        "pointer": {"type": "keyframes", "keys": keys}})


def moving_camera_trajectory(scene_name, name, eyes, target, about):
    """The camera receiver carried through `eyes` ((t, eye) pairs, looking at target),
    the other receivers still: hil/scenarios/moving_camera.sh checks the occlusion from
    every viewpoint on the way."""
    with open(os.path.join(HERE, scene_name + ".json")) as f:
        doc = json.load(f)
    keys = [dict(still_camera_at(doc, eye, target), t=t) for t, eye in eyes]
    for k in keys:
        del k["type"]
    write_trajectory(name, {
        "format": "arkiosk-trajectory", "version": 1,
        "about": about + " Written by hil/scenes/make_scenes.py",
        "camera": {"type": "keyframes", "keys": keys},
        "object": {"type": "static", "position": [0.2, 0.0, 1.0], "quaternion": [1, 0, 0, 0]},
        "pointer": {"type": "static", "position": [0.5, 0.0, 0.5], "quaternion": [1, 0, 0, 0]}})


def moving_camera_trajectories():
    moving_camera_trajectory(
        "table", "walk-round-table.json",
        [(0.0, [-1.6, -1.9, 1.7]), (1.0, [-1.6, -1.9, 1.7]), (5.0, [0.3, -2.6, 1.55]), (9.0, [1.8, -1.6, 1.9]),
         (10.0, [1.8, -1.6, 1.9])],
        [0.0, 0.6, 0.75],
        "The camera carried round the table from its front left to its front right, 1-9 s, looking at its centre.")
    moving_camera_trajectory(
        "doorway", "walk-past-doorway.json",
        [(0.0, [-1.5, -1.6, 2.0]), (1.0, [-1.5, -1.6, 2.0]), (5.0, [0.4, -2.8, 1.5]), (9.0, [1.5, -1.8, 1.8]),
         (10.0, [1.5, -1.8, 1.8])],
        [0.2, 1.4, 0.6],
        "The camera carried past the doorway from its front left to its front right, 1-9 s, looking through it.")


def target_views():
    """The camera flow through `arkiosk run` (hil/scenarios/field_camera.sh): the target
    camera's truth (a 640x480 pinhole, no distortion) and ten board views held 3 s each
    from 8 s, spread over the image and tilted up to 30 degrees, as a technician would.
    The scenario presses its buttons on this script's clock (its button script's "clock":
    "emulator"); the 8 s give a slow start of the appliance (about 5 s beside a heavy
    neighbour) time to open its buttons and walk the menu to the flow."""
    K = {"fx": 600.0, "fy": 598.0, "cx": 326.0, "cy": 238.0, "width": 640, "height": 480}
    square = 0.025
    board_centre = [4 * square, 2.5 * square, 0.0]  # of 9 x 6 inner corners

    def board_at(u, v, z, tilt_x_deg, tilt_y_deg):
        centre = [(u - K["cx"]) / K["fx"] * z, (v - K["cy"]) / K["fy"] * z, z]
        q = normalised(quat_mul(axis_angle([0, 1, 0], tilt_y_deg), axis_angle([1, 0, 0], tilt_x_deg)))
        t = [c - r for c, r in zip(centre, quat_rotate(q, board_centre))]
        return as_json((q, t))

    poses = [board_at(170, 130, 0.5, 20, -20), board_at(470, 130, 0.5, 20, 20), board_at(170, 350, 0.5, -20, -20),
             board_at(470, 350, 0.5, -20, 20), board_at(320, 240, 0.55, 0, 30), board_at(320, 240, 0.55, 30, 0),
             board_at(320, 130, 0.5, -25, 0), board_at(320, 350, 0.5, 25, 0), board_at(170, 240, 0.5, 0, -30),
             board_at(470, 240, 0.5, 0, 30)]
    views = [{"from_s": TARGET_FIRST_VIEW_S + TARGET_VIEW_EVERY_S * i, "T_camera_target": p} for i, p in enumerate(poses)]
    views.append({"from_s": TARGET_FIRST_VIEW_S + TARGET_VIEW_EVERY_S * len(poses), "out_of_view": True})
    write_trajectory("target-views.json", {
        "format": "arkiosk-target-views", "version": 1,
        "about": (f"The camera flow: {len(poses)} board views, {TARGET_VIEW_EVERY_S} s each from "
                  f"{TARGET_FIRST_VIEW_S} s, for arkiosk-emulate --target-camera. Written by hil/scenes/make_scenes.py"),
        "camera": K, "board": {"columns": 9, "rows": 6, "square_m": square}, "views": views})


TARGET_FIRST_VIEW_S = 8.0
TARGET_VIEW_EVERY_S = 3.0
REGISTRATION_FIRST_TOUCH_S = 10.0
REGISTRATION_TOUCH_EVERY_S = 4.0
REGISTRATION_HOLD_S = 3.5

demo_trajectories()
registration_trajectory()
moving_camera_trajectories()
target_views()


def carried_crate():
    """carry.json and carry-crate.json (the paper's discussion, issue 9): a real crate
    carries the tracker's object receiver in front of the table, from its left at 1 s to
    its right at 9 s, turning 30 degrees; then it is held still. It passes in front of a
    virtual vase standing on the table, and a virtual ball hangs over where it stops: a
    drop after 9 s must land the ball on the crate's top, where the crate is by then, not
    on the floor under the ball or where the crate was registered."""
    trajectory = "carry-crate.json"
    camera_receiver = {"type": "static", "position": [0.0, -0.4, -0.2], "quaternion": [1, 0, 0, 0]}
    pointer = {"type": "static", "position": [0.5, 0.0, 0.5], "quaternion": [1, 0, 0, 0]}
    # The receiver on the crate's lid, turned 5 degrees: not the identity, so that a
    # mount applied the wrong way round shows.
    crate_in_receiver = (axis_angle([0, 0, 1], 5), [0.02, -0.03, -0.2])
    write_trajectory(trajectory, {"format": "arkiosk-trajectory", "version": 1, "camera": camera_receiver,
                                  "object": camera_receiver, "pointer": pointer})
    # From higher than the table scene's camera, so that the crate's lid, where the ball
    # lands, is not seen edge-on in the depth map the drop collides with.
    doc = scene("carry", "discussion: a real crate carrying the object receiver", [0.3, -2.4, 2.2], 30,
                real=[FLOOR, room_wall("back wall", 3.0),
                      {"name": "table", "mesh": table(), "pose_in_world": pose(table_at), "colour": [0.55, 0.36, 0.2],
                       "material": "wood"}],
                virtual=[{"name": "vase", "mesh": {"box": [0.14, 0.14, 0.4]}, "pose_in_world": pose([0.05, 0.85, 0.97]),
                          "colour": [0.2, 0.45, 0.9]},
                         {"name": "ball", "mesh": {"sphere": 0.07}, "pose_in_world": pose([0.6, 0.0, 1.8]),
                          "colour": [0.95, 0.8, 0.1]}],
                landmarks=[{"name": f"table top corner {i + 1}", "world": c} for i, c in enumerate(corners)],
                trajectories={"object": "../trajectories/" + trajectory})
    rig_pose = doc["rig"]["tracker_in_world"]
    tracker_world = inverse((rig_pose["quaternion_wxyz"], rig_pose["translation_m"]))
    path = [(0.0, [-1.0, 0.0, 1.2], 0), (1.0, [-1.0, 0.0, 1.2], 0), (9.0, [0.6, 0.0, 1.2], 30), (10.0, [0.6, 0.0, 1.2], 30)]
    keys = []
    for t, at, yaw in path:
        world_crate = (axis_angle([0, 0, 1], yaw), at)
        q, p = compose(compose(tracker_world, world_crate), inverse(crate_in_receiver))
        keys.append({"t": t, "position": [round(c, 6) for c in p], "quaternion": [round(c, 6) for c in normalised(q)]})
    write_trajectory(trajectory, {
        "format": "arkiosk-trajectory", "version": 1,
        "about": ("A real crate carrying the object receiver from the table's front left (1 s) to its front right "
                  "(9 s), turning 30 degrees; the camera still. Written by hil/scenes/make_scenes.py"),
        "camera": camera_receiver, "object": {"type": "keyframes", "keys": keys}, "pointer": pointer})
    crate = {"name": "crate", "mesh": {"box": [0.5, 0.35, 0.35]}, "pose_in_world": as_json(compose(
                 compose(inverse(tracker_world), (keys[0]["quaternion"], keys[0]["position"])), crate_in_receiver)),
             "colour": [0.3, 0.5, 0.3], "material": "wood",
             "tracked_by": {"receiver": "object", "object_in_receiver": as_json(crate_in_receiver)}}
    doc["real"].append(crate)
    write("carry", doc)


carried_crate()
