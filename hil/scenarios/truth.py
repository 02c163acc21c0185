"""Ground truth for the figure scenarios, from the scene files alone.

Casts one ray per pixel through a scene (hil/scenes/*.json) from its camera, against the
boxes and spheres its objects are made of, in closed form (slab and quadratic tests), and
projects the real objects' box edges. Nothing here shares code with the appliance, its
renderer or the emulated camera, so the appliance's frames are checked against an
independent answer. Needs Debian's python3-numpy and python3-pil (/usr/bin/python3).
"""
import json
import sys

import numpy as np
from PIL import Image


def rotation(q_wxyz):
    w, x, y, z = (float(c) for c in q_wxyz)
    n = np.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def quat_of(R):
    """(w, x, y, z) of a rotation matrix (Shepperd: from its largest diagonal term, so
    it holds near 180 degrees too)."""
    t = np.trace(R)
    if t > 0:
        s = 2 * np.sqrt(1 + t)
        q = [s / 4, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s]
    else:
        i = int(np.argmax(np.diag(R)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2 * np.sqrt(1 + R[i, i] - R[j, j] - R[k, k])
        q = [0.0] * 4
        q[0] = (R[k, j] - R[j, k]) / s
        q[1 + i] = s / 4
        q[1 + j] = (R[j, i] + R[i, j]) / s
        q[1 + k] = (R[k, i] + R[i, k]) / s
    return [float(c) for c in q]


def pose(p):
    return rotation(p["quaternion_wxyz"]), np.array(p["translation_m"], dtype=float)


def primitives(obj):
    """(kind, R_world, centre_world, size) for every box and sphere of one object."""
    R, t = pose(obj["pose_in_world"])
    mesh = obj["mesh"]
    parts = mesh["parts"] if "parts" in mesh else [mesh]
    out = []
    for part in parts:
        at = np.array(part.get("at", [0, 0, 0]), dtype=float)
        centre = R @ at + t
        if "box" in part:
            out.append(("box", R, centre, np.array(part["box"], dtype=float) / 2))
        elif "sphere" in part:
            out.append(("sphere", R, centre, float(part["sphere"])))
        else:
            raise SystemExit(f"truth.py: {obj['name']}: only boxes and spheres are cast")
    return out


def receiver_at(motion, at_s, where):
    """A receiver's pose in the tracker's frame: a static one, or keyframes at at_s
    (positions linear, orientations by the shortest slerp, held before the first key
    and after the last), as trajectory.hpp defines them."""
    if motion.get("type") == "static":
        return rotation(motion.get("quaternion", [1, 0, 0, 0])), np.array(motion["position"], dtype=float)
    if motion.get("type") != "keyframes" or at_s is None:
        raise SystemExit(f"truth.py: {where}: the camera is static, or keyframes at a given time")
    keys = motion["keys"]
    if at_s <= keys[0]["t"] or at_s >= keys[-1]["t"]:
        k = keys[0] if at_s <= keys[0]["t"] else keys[-1]
        return rotation(k["quaternion"]), np.array(k["position"], dtype=float)
    i = next(i for i in range(1, len(keys)) if keys[i]["t"] >= at_s)
    a, b = keys[i - 1], keys[i]
    u = (at_s - a["t"]) / (b["t"] - a["t"])
    qa, qb = np.array(a["quaternion"], dtype=float), np.array(b["quaternion"], dtype=float)
    qa, qb = qa / np.linalg.norm(qa), qb / np.linalg.norm(qb)
    if qa @ qb < 0:
        qb = -qb
    angle = np.arccos(min(1.0, qa @ qb))
    q = qa if angle < 1e-9 else (np.sin((1 - u) * angle) * qa + np.sin(u * angle) * qb) / np.sin(angle)
    p = (1 - u) * np.array(a["position"], dtype=float) + u * np.array(b["position"], dtype=float)
    return rotation(q), p


class Scene:
    """A scene seen by its camera: the scene file's pose, or, given a trajectory
    (hil/trajectories), its camera receiver's pose (static, or keyframes at at_s) through
    the scene's rig (tracker in world, camera in receiver), as the appliance tracks it."""

    def __init__(self, path, trajectory=None, at_s=None):
        self.doc = json.load(open(path))
        cam = self.doc["camera"]
        self.width, self.height = int(cam["width"]), int(cam["height"])
        self.fx, self.fy, self.cx, self.cy = (float(cam[k]) for k in ("fx", "fy", "cx", "cy"))
        self.R_wc, self.o_w = pose(cam["pose_in_world"])
        if trajectory:
            receivers = json.load(open(trajectory))
            R_wt, t_wt = pose(self.doc["rig"]["tracker_in_world"])
            R_rc, t_rc = pose(self.doc["rig"]["camera_in_receiver"])
            R_tr, t_tr = receiver_at(receivers["camera"], at_s, trajectory)
            self.R_wc = R_wt @ R_tr @ R_rc
            self.o_w = R_wt @ (R_tr @ t_rc + t_tr) + t_wt
            # A real object that carries the object receiver is where the receiver puts it
            # (scene.hpp's tracked_by): T_world_tracker * T_tracker_rcv(at_s) * T_rcv_object.
            for obj in self.doc.get("real", []):
                if "tracked_by" not in obj:
                    continue
                R_to, t_to = receiver_at(receivers["object"], at_s, trajectory)
                R_ro, t_ro = pose(obj["tracked_by"]["object_in_receiver"])
                R_wo = R_wt @ R_to @ R_ro
                t_wo = R_wt @ (R_to @ t_ro + t_to) + t_wt
                obj["pose_in_world"] = {"translation_m": t_wo.tolist(), "quaternion_wxyz": quat_of(R_wo)}
        clip = self.doc.get("clip", {})  # the scene loader's defaults
        self.near = float(clip.get("near_m", 0.05))
        self.far = float(clip.get("far_m", 20.0))

    def objects(self, kind):
        return self.doc.get(kind, [])

    def rays(self):
        """Every pixel's ray in the world, scaled so that t is the camera's Z."""
        u, v = np.meshgrid(np.arange(self.width, dtype=float), np.arange(self.height, dtype=float))
        d_cam = np.stack([(u - self.cx) / self.fx, (v - self.cy) / self.fy, np.ones_like(u)], axis=-1)
        return d_cam @ self.R_wc.T

    def depth(self, kind):
        """The Z of the nearest surface of the scene's `kind` ("real" or "virtual") per
        pixel; inf where the ray meets none inside the clip range."""
        d = self.rays()
        best = np.full(d.shape[:2], np.inf)
        for obj in self.objects(kind):
            for shape, R, c, size in primitives(obj):
                t = box_hit(self.o_w, d, R, c, size) if shape == "box" else sphere_hit(self.o_w, d, c, size)
                t[(t < self.near) | (t > self.far)] = np.inf
                best = np.minimum(best, t)
        return best

    def project(self, p_world):
        """Pixel coordinates and Z of world points (N x 3)."""
        p = (p_world - self.o_w) @ self.R_wc
        z = p[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.stack([self.fx * p[:, 0] / z + self.cx, self.fy * p[:, 1] / z + self.cy], axis=-1), z

    def real_edges(self, samples_per_m=2000):
        """Pixels on the real objects' box edges, in front of the near plane: a boolean
        image. The renderer's wireframe draws every edge, hidden ones too."""
        mask = np.zeros((self.height, self.width), dtype=bool)
        corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
        pairs = [(i, j) for i in range(8) for j in range(i + 1, 8) if np.sum(corners[i] != corners[j]) == 1]
        for obj in self.objects("real"):
            for shape, R, c, half in primitives(obj):
                if shape != "box":
                    continue
                world = (corners * half) @ R.T + c
                for i, j in pairs:
                    n = max(2, int(np.linalg.norm(world[j] - world[i]) * samples_per_m))
                    s = np.linspace(0, 1, n)[:, None]
                    px, z = self.project(world[i] + s * (world[j] - world[i]))
                    keep = z > self.near
                    uv = np.rint(px[keep]).astype(int)
                    inside = (uv[:, 0] >= 0) & (uv[:, 0] < self.width) & (uv[:, 1] >= 0) & (uv[:, 1] < self.height)
                    mask[uv[inside, 1], uv[inside, 0]] = True
        return mask


def box_hit(o, d, R, c, half):
    o_b = (o - c) @ R
    d_b = d @ R
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (-half - o_b) / d_b
        t2 = (half - o_b) / d_b
    t_near = np.nanmax(np.minimum(t1, t2), axis=-1)
    t_far = np.nanmin(np.maximum(t1, t2), axis=-1)
    return np.where((t_far >= t_near) & (t_far > 0), np.where(t_near > 0, t_near, t_far), np.inf)


def sphere_hit(o, d, c, r):
    oc = o - c
    a = np.sum(d * d, axis=-1)
    b = 2 * (d @ oc)
    disc = b * b - 4 * a * (oc @ oc - r * r)
    root = np.sqrt(np.maximum(disc, 0))
    t0, t1 = (-b - root) / (2 * a), (-b + root) / (2 * a)
    t = np.where(t0 > 0, t0, t1)
    return np.where((disc >= 0) & (t > 0), t, np.inf)


def dilate(mask, radius):
    out = mask.copy()
    for dy in range(-radius, radius + 1):
        for dx in range(-radius, radius + 1):
            shifted = np.zeros_like(mask)
            ys = slice(max(dy, 0), mask.shape[0] + min(dy, 0))
            xs = slice(max(dx, 0), mask.shape[1] + min(dx, 0))
            yd = slice(max(-dy, 0), mask.shape[0] + min(-dy, 0))
            xd = slice(max(-dx, 0), mask.shape[1] + min(-dx, 0))
            shifted[ys, xs] = mask[yd, xd]
            out |= shifted
    return out


def boundary(mask):
    return mask ^ dilate(mask, 1) | mask ^ ~dilate(~mask, 1)


def keyed(png):
    """The appliance's alpha-keyed snapshot: where a virtual object (or an overlay) is.
    The virtual objects' shadows on the real surfaces are in the key too, as black of
    their opacity over nothing (docs/models.md); a lit object is never exactly black, so
    black pixels are left out."""
    image = np.asarray(Image.open(png).convert("RGBA"))
    return (image[:, :, 3] > 127) & (image[:, :, :3].max(axis=2) > 0)


def occlusion_check(scene_path, png, trajectory=None, at_s=None, band_px=2):
    """The virtual objects' visible pixels in the snapshot against the cast truth: the
    virtual surface nearer than the real one. Disagreement is counted only outside a
    band around the truth's edges (rasterisation and soft edges live there): the edge
    pixels on both sides, grown by band_px. Returns the truth mask and the figures."""
    scene = Scene(scene_path, trajectory, at_s)
    real, virtual = scene.depth("real"), scene.depth("virtual")
    truth = virtual < real
    hidden = np.isfinite(virtual) & ~truth
    got = keyed(png)
    if got.shape != truth.shape:
        raise SystemExit(f"truth.py: {png} is {got.shape[1]}x{got.shape[0]}, the scene's camera "
                         f"{truth.shape[1]}x{truth.shape[0]}")
    band = dilate(boundary(truth), band_px)
    wrong = (got != truth) & ~band
    union = np.count_nonzero(got | truth)
    return truth, {
        "truth_visible_px": int(np.count_nonzero(truth)),
        "truth_hidden_px": int(np.count_nonzero(hidden)),
        "got_visible_px": int(np.count_nonzero(got)),
        "iou": float(np.count_nonzero(got & truth) / union) if union else 1.0,
        "wrong_outside_band_px": int(np.count_nonzero(wrong)),
        "shown_where_hidden_px": int(np.count_nonzero(got & hidden & ~band)),
        "band_px": band_px,
    }


def wireframe_check(scene_path, png_with, png_without, trajectory=None, band_px=2):
    """The registered real models' wireframe (the pixels the overlay adds) against the
    real boxes' edges projected through the scene's camera."""
    scene = Scene(scene_path, trajectory)
    with_lines, without = keyed(png_with), keyed(png_without)
    lines = with_lines & ~without
    edges = scene.real_edges()
    margin = np.zeros_like(edges)
    margin[band_px:scene.height - band_px, band_px:scene.width - band_px] = True
    # Edges over a virtual object cannot be told from it: only judge them elsewhere.
    judged_edges = edges & margin & ~dilate(without, band_px)
    near_edge = dilate(edges, band_px)
    near_line = dilate(lines, band_px)
    return {
        "line_px": int(np.count_nonzero(lines)),
        "edge_px": int(np.count_nonzero(judged_edges)),
        "lines_on_an_edge": float(np.count_nonzero(lines & near_edge) / max(1, np.count_nonzero(lines))),
        "edges_drawn": float(np.count_nonzero(judged_edges & near_line) / max(1, np.count_nonzero(judged_edges))),
        "band_px": band_px,
    }


if __name__ == "__main__":
    usage = ("usage: truth.py occlusion SCENE.json SNAPSHOT.png [TRAJECTORY.json [AT_S]]\n"
             "       truth.py wireframe SCENE.json WITH_WIREFRAME.png WITHOUT.png [TRAJECTORY.json]")
    args = sys.argv[1:]
    if len(args) in (3, 4, 5) and args[0] == "occlusion":
        print(json.dumps(occlusion_check(*args[1:4], *(float(a) for a in args[4:]))[1]))
    elif len(args) in (4, 5) and args[0] == "wireframe":
        print(json.dumps(wireframe_check(*args[1:])))
    else:
        raise SystemExit(usage)
