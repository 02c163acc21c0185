#!/usr/bin/env bash
# The tracked camera moving (the paper's discussion, issue 9): the camera receiver is
# carried round the table (model-based occlusion) and past the doorway (depth-based:
# the depth map is re-rendered from the registered models for each frame's pose), and
# the occlusion must stay right from every viewpoint. The emulated camera and the
# emulated tracker play one trajectory on one clock (arkiosk-emulate passes its origin
# to the in-process tracker); each keyed snapshot is checked against truth.py's cast of
# the scene from the camera's pose at that frame's capture time.
# usage: moving_camera.sh ARKIOSK ARTIFACTS_DIR
set -u
source "$(dirname "$0")/../../tests/lib/cli_assert.sh"
source "$(dirname "$0")/scenario.sh"
begin_scenario "$1" "$2"
echo '{"presses": []}' >"$dir/no-presses.json"

# usage: walk SCENE OCCLUSION TRAJECTORY
walk() {
  local scene=$1 occlusion=$2 trajectory="$here/../trajectories/$3" d="$dir/$1"
  mkdir -p "$d"
  write_run_config "$d/arkiosk.toml" "$d" "$scene" 1280 720 <<TOML
[render]
occlusion = "$occlusion"
output = "alpha"
TOML
  run 0 "the appliance renders the $scene scene while the camera moves ($occlusion occlusion)" -- \
    "$emulate" --events "$d/emulate.jsonl" --camera "$scene" --trajectory "$trajectory" -- umockdev-wrapper "$arkiosk" --config "$d/arkiosk.toml" \
    run --max-s 60 --snapshot-dir "$d" --snapshot view-1=0.5 --snapshot view-2=2.5 --snapshot view-3=4.5 \
    --snapshot view-4=6.5 --exit-after-snapshots \
    --test-emulate-buttons "$dir/no-presses.json" --test-emulate-tracker "$trajectory"
  cp "$out" "$d/run.json"
  cp "$err" "$d/run.log"
  trajectory_origin "$d/emulate.jsonl"
  PYTHONPATH="$here" /usr/bin/python3 - "$d/run.json" "$here/../scenes/$scene.json" "$trajectory" "$origin" \
    >"$d/check.json" <<'PY'
import json, sys
import numpy as np
import truth
run, scene, trajectory, origin = json.load(open(sys.argv[1])), sys.argv[2], sys.argv[3], int(sys.argv[4])
views, masks = {}, []
for name, frame in sorted(run["snapshot_frames"].items()):
    at_s = (frame["capture_ns"] - origin) * 1e-9
    mask, figures = truth.occlusion_check(scene, run["snapshots"][name], trajectory, at_s)
    views[name] = dict(figures, at_s=at_s, camera_pose=frame["camera_pose"])
    masks.append(mask)
moved = float(np.count_nonzero(masks[0] & masks[-1]) / max(1, np.count_nonzero(masks[0] | masks[-1])))
print(json.dumps({"views": views, "first_last_iou": moved}))
PY
  cat "$d/check.json"
  json_true "$d/check.json" "len(j['views']) == 4 and all(v['camera_pose'] == 'tracked' for v in j['views'].values())" \
    "four views were taken, each from the tracked camera's pose (not the scene's)"
  json_true "$d/check.json" "all(v['truth_hidden_px'] > 200 for v in j['views'].values()) and sum(v['truth_hidden_px'] for v in j['views'].values()) > 10000" \
    "every view has virtual surface hidden by real surface (over 10000 pixels in all)"
  json_true "$d/check.json" "j['views']['view-4']['at_s'] - j['views']['view-1']['at_s'] > 5.5 and j['first_last_iou'] < 0.6" \
    "the camera moved between the first and last view (their truth masks overlap less than 60 %)"
  json_true "$d/check.json" "all(v['iou'] > 0.993 for v in j['views'].values())" \
    "in every view the visible virtual pixels match the truth (IoU > 0.993 while moving)"
  json_true "$d/check.json" "all(v['wrong_outside_band_px'] <= 20 and v['shown_where_hidden_px'] <= 10 for v in j['views'].values())" \
    "in every view at most 20 pixels disagree beyond the truth's edge band, and nothing hidden shows"
}

walk table model walk-round-table.json
walk doorway depth walk-past-doorway.json
finish
