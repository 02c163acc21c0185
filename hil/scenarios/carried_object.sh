#!/usr/bin/env bash
# A real object carrying the tracker's object receiver (the paper's discussion, issue 9):
# the carry scene's crate is carried in front of the table (hil/trajectories/carry-crate.json)
# and its registered model must go with it. The emulated camera renders the crate where
# the receiver puts it; the appliance reads the same receiver through hidapi and moves
# the model. Each keyed snapshot is checked against truth.py's cast of the scene with the
# crate at its pose at that frame's capture time (model-based occlusion of the virtual
# vase behind it), and a drop from the menu once the crate stands still must land the
# virtual ball on the crate's top where it is then: the registered pose, 1.6 m to the
# left, has only floor under the ball.
# usage: carried_object.sh ARKIOSK ARTIFACTS_DIR
set -u
source "$(dirname "$0")/../../tests/lib/cli_assert.sh"
source "$(dirname "$0")/scenario.sh"
begin_scenario "$1" "$2"
trajectory="$here/../trajectories/carry-crate.json"
write_run_config "$dir/arkiosk.toml" "$dir" carry 1280 720 <<TOML
[render]
occlusion = "model"
output = "alpha"
# Down is the world's -z, not the screen's: this camera looks 30 degrees down.
[gravity]
frame = "world"
x = 0.0
y = 0.0
z = -1.0
TOML
# The menu, from when the button driver has opened its lines: OK opens it, Down to
# "Drop objects" and OK (select:drop, 0.5 s apart), Back closes it. The crate stands still from 9 s of
# the trajectory, 1-2 s less of the appliance's time.
write_presses "$dir/presses.json" "ok 10.0" "select:drop 10.5" "back 12.5"
run 0 "the appliance follows the carried crate on the emulated devices" -- \
"$emulate" --events "$dir/emulate.jsonl" --camera carry --trajectory "$trajectory" -- umockdev-wrapper "$arkiosk" --config "$dir/arkiosk.toml" --events "$dir/events.jsonl" \
  run --max-s 60 --snapshot-dir "$dir" --snapshot view-1=2 --snapshot view-2=4 --snapshot view-3=6 \
  --snapshot view-4=8 --snapshot rest=rest+1 --exit-after-snapshots \
  --test-emulate-buttons "$dir/presses.json" --test-emulate-tracker "$trajectory"
cp "$out" "$dir/run.json"
buttons_ran_on "$out"
cp "$err" "$dir/run.log"
event_true "$dir/events.jsonl" "len(of('menu_command', command='drop objects')) == 1 and len(of('drop_at_rest')) == 1" \
  "the buttons reached Drop objects through the real libgpiod, once, and the drop came to rest"
trajectory_origin "$dir/emulate.jsonl"
PYTHONPATH="$here" /usr/bin/python3 - "$dir/run.json" "$here/../scenes/carry.json" "$trajectory" "$origin" \
  >"$dir/check.json" <<'PY'
import json, sys
import numpy as np
import truth
run, scene_path, trajectory, origin = json.load(open(sys.argv[1])), sys.argv[2], sys.argv[3], int(sys.argv[4])
views = {}
# After the drop the virtual objects are where they came to rest (checked below): the
# "rest" view is cast with them there.
rested = json.load(open(scene_path))
for o in rested["virtual"]:
    o["pose_in_world"] = run["objects"][o["name"]]["pose_in_world"]
rested_path = sys.argv[1] + ".rested-scene.json"
json.dump(rested, open(rested_path, "w"))
for name, frame in sorted(run["snapshot_frames"].items()):
    at_s = (frame["capture_ns"] - origin) * 1e-9
    mask, figures = truth.occlusion_check(rested_path if name == "rest" else scene_path, run["snapshots"][name],
                                          trajectory, at_s)
    crate_truth = next(o for o in truth.Scene(scene_path, trajectory, at_s).objects("real") if o["name"] == "crate")
    used = frame["tracked_objects"]["crate"]
    figures["crate_off_mm"] = 1e3 * float(np.linalg.norm(np.subtract(used["pose_in_world"]["translation_m"],
                                                                     crate_truth["pose_in_world"]["translation_m"])))
    figures["crate_x_m"] = crate_truth["pose_in_world"]["translation_m"][0]
    views[name] = dict(figures, at_s=at_s, crate_pose=used["pose"])
# The ball's rest against the crate where it stands after 9 s: its lid 0.175 m above
# its centre at z = 1.2, turned 30 degrees about z at (0.6, 0).
end = next(o for o in truth.Scene(scene_path, trajectory, 1e3).objects("real") if o["name"] == "crate")
R, t = truth.pose(end["pose_in_world"])
ball = np.array(run["objects"]["ball"]["pose_in_world"]["translation_m"])
local = R.T @ (ball - t)
drops = {k: v for d in run["drops"] for k, v in d.items()}
print(json.dumps({"views": views, "ball_stop": drops.get("ball", {}).get("stop"),
                  "ball_above_lid_mm": 1e3 * (local[2] - 0.175 - 0.07),
                  "ball_in_lid": bool(abs(local[0]) < 0.25 and abs(local[1]) < 0.175)}))
PY
cat "$dir/check.json"
json_true "$dir/check.json" "len(j['views']) == 5 and all(v['crate_pose'] == 'tracked' for v in j['views'].values())" \
  "five views were taken, the crate's model placed by its receiver in each"
json_true "$dir/check.json" "max(v['crate_x_m'] for v in j['views'].values()) - min(v['crate_x_m'] for v in j['views'].values()) > 0.8" \
  "the crate moved more than 0.8 m between the views"
json_true "$dir/check.json" "all(v['crate_off_mm'] < 3 for v in j['views'].values())" \
  "in every view the appliance's crate model is within 3 mm of where the crate is"
json_true "$dir/check.json" "sum(v['truth_hidden_px'] for v in j['views'].values()) > 2000" \
  "the crate hides the virtual vase in some views (over 2000 hidden pixels in all)"
json_true "$dir/check.json" "all(v['iou'] > 0.993 for v in j['views'].values())" \
  "in every view the visible virtual pixels match the truth (IoU > 0.993)"
json_true "$dir/check.json" "all(v['wrong_outside_band_px'] <= 20 and v['shown_where_hidden_px'] <= 10 for v in j['views'].values())" \
  "in every view at most 20 pixels disagree beyond the truth's edge band, and nothing hidden shows"
json_true "$dir/check.json" "j['ball_stop'] == 'resting' and j['ball_in_lid'] and abs(j['ball_above_lid_mm']) < 2.5" \
  "the dropped ball rests on the crate's lid where the crate is now (within 2.5 mm)"
finish
