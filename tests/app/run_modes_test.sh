#!/usr/bin/env bash
# Every value of the appliance's drawing and physics modes takes effect in `arkiosk run`
# (issue 23: render.output = "depth" used to pass the schema and change nothing). The
# appliance runs the table scene over a flat grey camera (a file), with the pointer's
# calibration in its state so that its real-time loop starts, and keeps one snapshot:
#   render.output     composite shows the grey camera, luma puts the virtual objects on
#                     exact black, alpha makes the rest transparent, depth draws grey
#                     levels only (the depth buffer) and many of them;
#   render.occlusion  none shows more of the virtual chairs than model (the real table
#                     hides their legs), depth the same as model within 1 % of pixels
#                     (both see the registered models), and the depth map's bias, which
#                     only depth-based occlusion reads, pushes the table back behind the
#                     chairs in depth and changes nothing in model;
#   render.edges      soft differs from hard, and only along edges;
#   physics.points, physics.out_of_view and gravity.frame: the real-time loop's own
#                     objects (its manipulation_on event) carry them; gravity in the
#                     world's frame is the scene camera's rotation applied to it (from
#                     the scene file, computed here).
# The menu's choices saved under their old names (off, alpha_key) still load as aliases.
# Each mode's values come from `arkiosk config show` (the one table of names), so a value
# added to a mode without a check here fails this test. The display, camera source, format
# and buffers modes are the devices' own tests' (app_render_cli, app_camera_cli, hil_*,
# hil_vm.*: docs/testing.md).
# usage: run_modes_test.sh ARKIOSK SCENES_DIR
set -u
arkiosk=$1
scenes=$2
source "$(dirname "$0")/../lib/cli_assert.sh"
lib="$(cd "$(dirname "$0")/../lib" && pwd)"
work=$(mktemp -d)
trap 'rm -rf "$out" "$err" "$work"' EXIT

python3 - "$work/grey.png" <<'PY'
import struct, sys, zlib
w, h = 1280, 720  # the table scene's camera
raw = b''.join(b'\x00' + bytes([128, 128, 128]) * w for _ in range(h))
def chunk(kind, body):
    return struct.pack('>I', len(body)) + kind + body + struct.pack('>I', zlib.crc32(kind + body))
open(sys.argv[1], 'wb').write(b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', struct.pack('>IIBBBBB', w, h, 8, 2, 0, 0, 0))
                              + chunk(b'IDAT', zlib.compress(raw)) + chunk(b'IEND', b''))
PY
mkdir -p "$work/state"
cat >"$work/state/pointer.json" <<'JSON'
{"arkiosk_state": 1, "schema": 1, "kind": "pointer_calibration", "saved_unix_ns": 1797842065591902663,
 "data": {"inliers": 60, "total": 60, "rms_m": 0.0003, "pivot_in_tracker_m": [0.1, 0.05, 0.8],
          "tip_in_receiver_m": [0.0, 0.0, 0.15]}}
JSON

# One run: NAME, then the modes as TOML dotted keys (before any table header); STATE
# the state folder (default $work/state).
appliance() {
  local name=$1 line
  shift
  {
    for line in "$@"; do echo "$line"; done
    printf '[state]\ndir = "%s"\n' "${STATE:-$work/state}"
    printf '[camera]\nsource = "file"\nfile = "%s"\nwidth = 1280\nheight = 720\n' "$work/grey.png"
    printf '[display]\nbackend = "headless"\n[world]\nscene = "table"\n'
  } >"$work/$name.toml"
  chmod 600 "$work/$name.toml"
  run 0 "run with $*" -- "$arkiosk" --config "$work/$name.toml" --events "$work/$name.jsonl" run \
    --snapshot "$name=0.3" --snapshot-dir "$work" --exit-after-snapshots --max-s 60
}
# The gravity runs' drops would move the objects: every picture compared with another
# has the same physics.
appliance composite 'render.output = "composite"' 'physics.points = "bbox"'
appliance luma 'render.output = "luma"'
appliance alpha 'render.output = "alpha"' 'physics.points = "vertices"'
appliance depth 'render.output = "depth"' 'physics.out_of_view = "collides"'
appliance none 'render.output = "luma"' 'render.occlusion = "none"'
appliance depth_occlusion 'render.output = "luma"' 'render.occlusion = "depth"'
appliance depth_biased 'render.output = "luma"' 'render.occlusion = "depth"' 'render.depth_bias_per_m = 0.3'
appliance model_biased 'render.output = "luma"' 'render.depth_bias_per_m = 0.3'
appliance soft 'render.output = "luma"' 'render.edges = "soft"'
appliance world 'render.output = "composite"' 'gravity.frame = "world"' 'gravity.y = 0.0' 'gravity.z = -1.0'
mkdir -p "$work/old-state"
cp "$work/state/pointer.json" "$work/old-state/"
cat >"$work/old-state/preferences.json" <<'JSON'
{"arkiosk_state": 1, "schema": 1, "kind": "appliance_preferences", "saved_unix_ns": 1797842065591902663,
 "data": {"occlusion": "off", "output": "alpha_key"}}
JSON
STATE=$work/old-state appliance preferences 'render.output = "composite"'

: >"$work/empty.toml"
chmod 600 "$work/empty.toml"
run 0 "config show" -- "$arkiosk" --config "$work/empty.toml" config show
python3 - "$work" "$lib" "$out" "$scenes/table.json" <<'PY' || failures=$((failures + 1))
import json, math, re, sys
sys.path.insert(0, sys.argv[2])
from png_rows import rows
work, shown, scene = sys.argv[1], open(sys.argv[3]).read(), json.load(open(sys.argv[4]))
bad = []
def check(ok, what):
    print(("ok: " if ok else "FAIL: ") + what)
    if not ok:
        bad.append(what)

# Which run checks each value: every value `config show` lists must have one.
checked = {
    'render.output': {'composite', 'luma', 'alpha', 'depth'},
    'render.occlusion': {'model', 'none', 'depth'},
    'render.edges': {'hard', 'soft'},
    'physics.points': {'bbox', 'vertices', 'hierarchy'},
    'physics.out_of_view': {'free', 'collides'},
    'gravity.frame': {'screen', 'world'},
}
table, lines, seen = None, shown.splitlines(), set()
for i, line in enumerate(lines):
    if line.startswith('['):
        table = line.strip('[]')
    m = re.match(r'# .*\(one of (.*)\)$', line)
    full = f'{table}.{lines[i + 1].split(" =")[0]}' if m else None
    if full in checked:
        seen.add(full)
        choices = set(re.findall(r'"([^"]*)"', m.group(1)))
        check(choices == checked[full], f'{full}: every value ({", ".join(sorted(choices))}) has a check here')
check(seen == set(checked), 'config show lists each of these modes\' values')

# The pictures below the banner of missing devices (the top quarter).
def region(name, alpha=False):
    r = rows(f'{work}/{name}.png', alpha)
    return [px for row in r[len(r) // 4:] for px in row]
composite, luma, alpha, depth = region('composite', True), region('luma'), region('alpha', True), region('depth')
n = len(luma)
share = lambda pixels, test: sum(1 for p in pixels if test(p)) / len(pixels)
grey = lambda p: all(abs(c - 128) <= 3 for c in p[:3])
check(share(composite, grey) > 0.3 and share(composite, lambda p: p[3] == 255) == 1.0,
      'output composite: the grey camera shows, nothing transparent')
check(share(luma, lambda p: p == (0, 0, 0)) > 0.3 and share(luma, grey) < 0.01,
      'output luma: the virtual objects on exact black, no camera')
check(share(alpha, lambda p: p[3] == 0) > 0.3, 'output alpha: the rest is transparent')
levels = {p[0] for p in depth}
check(share(depth, lambda p: p[0] == p[1] == p[2]) == 1.0 and len(levels) > 20,
      f'output depth: grey levels only, {len(levels)} of them (the depth buffer, not the camera)')
virtual = lambda pixels: sum(1 for p in pixels if p != (0, 0, 0))
model_px, none_px, depth_px = virtual(luma), virtual(region('none')), virtual(region('depth_occlusion'))
print(f'virtual pixels: occlusion model {model_px}, none {none_px}, depth {depth_px}')
check(none_px > 1.05 * model_px > 0, 'occlusion none shows more of the virtual objects than model (the table hides them)')
check(abs(depth_px - model_px) <= 0.01 * n, 'occlusion depth hides what model hides, within 1 % of pixels')
biased_px, model_biased_px = virtual(region('depth_biased')), virtual(region('model_biased'))
print(f'with a depth bias of 0.3 per metre: depth {biased_px}, model {model_biased_px}')
check(biased_px > 1.05 * depth_px and model_biased_px == model_px,
      'the depth bias (depth-based only) shows more of the chairs in depth and nothing changes in model')
soft = region('soft')
differ = sum(1 for a, b in zip(luma, soft) if a != b)
check(0 < differ < 0.05 * n, f'edges soft differ from hard in {differ} pixels, along the edges only')

def manipulation(name):
    events = [json.loads(l) for l in open(f'{work}/{name}.jsonl')]
    on = [e for e in events if e['type'] == 'manipulation_on']
    return on[0] if len(on) == 1 else {'points': None, 'world': '', 'gravity_screen': [0, 0, 0]}
for name, points in [('luma', 'hierarchy'), ('composite', 'bbox'), ('alpha', 'vertices')]:
    check(manipulation(name)['points'] == points, f'physics.points {points}: the real-time loop tests {points}')
for name, view in [('luma', 'free'), ('depth', 'collides')]:
    check(manipulation(name)['world'].endswith(f'out of view {view}'), f'physics.out_of_view {view}: the loop\'s world says so')
check(manipulation('luma')['gravity_screen'] == [0.0, 1.0, 0.0], 'gravity.frame screen: the configured 0, 1, 0 as it is')
w, x, y, z = scene['camera']['pose_in_world']['quaternion_wxyz']
R = [[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]]
want = [sum(R[r][c] * g for r, g in enumerate([0.0, 0.0, -1.0])) for c in range(3)]  # R^T g
got = manipulation('world')['gravity_screen']
check(all(abs(a - b) < 1e-4 for a, b in zip(got, want)),
      f'gravity.frame world: the world\'s 0, 0, -1 on the camera\'s screen, {got} (want {want})')
started = [json.loads(l) for l in open(f'{work}/preferences.jsonl') if '"started"' in l]
check([(e['occlusion'], e['output']) for e in started] == [('none', 'alpha')],
      'preferences saved as off and alpha_key load as none and alpha (aliases)')
check(share(region('preferences', True), lambda p: p[3] == 0) > 0.3, 'and the alpha key is what is shown')
sys.exit(1 if bad else 0)
PY
finish
