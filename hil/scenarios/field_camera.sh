#!/usr/bin/env bash
# The camera flow end to end through the appliance (`arkiosk run`): arkiosk-emulate
# serves the target camera, a pinhole of known intrinsics over a chessboard that its
# script (hil/trajectories/target-views.json) holds up in ten views, 3 s each. The
# emulated buttons open the menu, start "Calibrate camera", capture each view with OK,
# go down to Solve, and accept. The truth is the pinhole's: fx 600, fy 598, cx 326,
# cy 238 px at 640x480. The stored intrinsics must be within 1 % of it, and the verdict
# screen (read back by tesseract) must call the result good.
# usage: field_camera.sh ARKIOSK ARTIFACTS_DIR
set -u
source "$(dirname "$0")/../../tests/lib/cli_assert.sh"
source "$(dirname "$0")/scenario.sh"
begin_scenario "$1" "$2"
views="$here/../trajectories/target-views.json"

write_run_config "$dir/arkiosk.toml" "$dir" table 640 480 </dev/null
# Times on the emulator's clock (arkiosk-emulate's start, its target camera's t = 0), so
# that each OK captures the view it is meant for however long the appliance took to start:
# view i is up from 8 + 3i s to 11 + 3i s, captured 1.5 s into it; the menu is walked to
# the flow at 6 s, once the buttons are open (1-2 s after the start here, about 5 s beside
# a heavy neighbour). Solve is pressed at 38.6 s, and the verdict accepted 3.4 s later.
captures=()
for i in $(seq 0 9); do captures+=("ok $(( 3 * i + 9 )).5"); done
CLOCK=emulator write_presses "$dir/presses.json" "ok 6.0" "select:camera 6.6" "${captures[@]}" "down 38.0" "ok 38.6" "ok 42.0" \
  "back 42.7"
run 0 "the appliance calibrates the camera from its menu against the emulated target camera" -- \
  "$emulate" --target-camera "$views" -- umockdev-wrapper "$arkiosk" --config "$dir/arkiosk.toml" --events "$dir/events.jsonl" \
  run --max-s 90 --snapshot-dir "$dir" --snapshot verdict=verdict+1 --snapshot after=verdict+4.5 --exit-after-snapshots \
  --test-emulate-buttons "$dir/presses.json"
cp "$out" "$dir/run.json"
buttons_ran_on "$out"
cp "$err" "$dir/run.log"
event_true "$dir/events.jsonl" "of('error') == []" "no error (a press due before the buttons opened would be one)"
event_true "$dir/events.jsonl" "[x['views'] for x in of('camera_view_captured')] == list(range(1, 11))" \
  "ten views were captured, one per press"
event_true "$dir/events.jsonl" "[x['verdict'] for x in of('calibration_result', flow='camera')] == ['good']" \
  "the camera was solved once, and judged good"
event_true "$dir/events.jsonl" "len(of('calibration_accepted', flow='camera')) == 1 and of('state_saved', name='camera')[0]['path'] == '$dir/state/camera.json'" \
  "the accepted camera calibration was saved, to camera.json"
/usr/bin/python3 - "$dir/state/camera.json" >"$dir/check.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))["data"]
k = d["intrinsics"]
truth = {"fx": 600.0, "fy": 598.0, "cx": 326.0, "cy": 238.0}
print(json.dumps({"got": {n: k[n] for n in truth}, "size": [k["width"], k["height"]],
                  "error_percent": {n: 100 * abs(k[n] - v) / v for n, v in truth.items()}}))
PY
cat "$dir/check.json"
json_true "$dir/check.json" "max(j['error_percent'].values()) < 1.0" "fx, fy, cx and cy within 1 % of the pinhole's"
json_true "$dir/check.json" "j['size'] == [640, 480]" "the calibration is stored for the target camera's 640x480 image"
event_true "$dir/events.jsonl" "(r := of('calibration_result', flow='camera')[0]) and [(x['title'], x['body'], x['legend']) for x in of('menu_screen', screen='verdict')][:1] == [('Calibrate camera', [f\"RMS {r['figures']['rms_px']:.2f} px: good\", r['message']], 'OK: accept  Back: reject')]" \
  "the verdict screen says it whole: the figure and its verdict, the solver's message, OK to accept"
screen_reads "$dir/verdict.png" '*Calibrate camera*good*accept*' "the verdict screen reads the result as good, OK to accept"
finish
