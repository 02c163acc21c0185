#!/usr/bin/env bash
# The pointer flow end to end through the appliance (`arkiosk run`), as a technician does
# it on the box: the emulated buttons (5 ms of contact bounce, through the real libgpiod)
# open the menu, go down to "Calibrate pointer" and start it while the emulated tracker
# (the real hidapi under umockdev) pivots the pointer about a fixed point; OK accepts
# the verdict and Back closes the menu. The truth is the trajectory's: the tip 150 mm
# along the receiver's z. The stored tip must be within 1 mm of it, the verdict screen
# must say so, and the appliance must go on rendering after the flow.
# usage: field_pointer.sh ARKIOSK ARTIFACTS_DIR
set -u
source "$(dirname "$0")/../../tests/lib/cli_assert.sh"
source "$(dirname "$0")/scenario.sh"
begin_scenario "$1" "$2"

write_run_config "$dir/arkiosk.toml" "$dir" table 1280 720 <<TOML
[menu]
countdown_s = 1.0
TOML
write_presses "$dir/presses.json" "ok 1.0" "select:pointer 1.6 0.6" "ok 15.0" "back 16.0"
trajectory="$here/../trajectories/pivot-calibration.json"
run 0 "the appliance calibrates the pointer from its menu on the emulated devices" -- \
  "$emulate" --camera table --trajectory "$trajectory" -- umockdev-wrapper "$arkiosk" --config "$dir/arkiosk.toml" --events "$dir/events.jsonl" \
  run --max-s 60 --snapshot-dir "$dir" --snapshot verdict=14.5 --snapshot after=18 --exit-after-snapshots \
  --test-emulate-buttons "$dir/presses.json" --test-emulate-tracker "$trajectory"
cp "$out" "$dir/run.json"
buttons_ran_on "$out"
cp "$err" "$dir/run.log"
event_true "$dir/events.jsonl" "[(x['verdict'], x['figures'] is not None) for x in of('calibration_result', flow='pointer')] == [('good', True)]" \
  "the pointer was solved once, and judged good"
event_true "$dir/events.jsonl" "len(of('calibration_accepted', flow='pointer')) == 1 and of('state_saved', name='pointer')[0]['path'] == '$dir/state/pointer.json'" \
  "the accepted pointer calibration was saved, to pointer.json"
json_true "$out" "j['ended'] == 'snapshots taken' and j['button_events'] == 10" \
  "5 presses and their 5 releases reached the appliance through the real libgpiod, and it ran on"
/usr/bin/python3 - "$dir/state/pointer.json" >"$dir/check.json" <<'PY'
import json, math, sys
tip = json.load(open(sys.argv[1]))["data"]["tip_in_receiver_m"]
print(json.dumps({"tip_mm": [1e3 * v for v in tip], "error_mm": 1e3 * math.dist(tip, [0.0, 0.0, 0.15])}))
PY
cat "$dir/check.json"
json_true "$dir/check.json" "j['error_mm'] < 1.0" "the stored tip is the trajectory's within 1 mm"
event_true "$dir/events.jsonl" "(r := of('calibration_result', flow='pointer')[0]) and [(x['title'], x['body'], x['legend']) for x in of('menu_screen', screen='verdict')][:1] == [('Calibrate pointer', [f\"Error {r['figures']['rms_m'] * 1e3:.2f} mm: good\", f\"Left out: {r['figures']['total'] - r['figures']['inliers']} of {r['figures']['total']} poses\", r['message']], 'OK: accept  Back: reject')]" \
  "the verdict screen says it whole: the figure and its verdict, the poses the robust fit left out, the solver's message, OK to accept"
screen_reads "$dir/verdict.png" '*Calibrate pointer*good*accept*' "the verdict screen reads the pointer's error as good, OK to accept"
finish
