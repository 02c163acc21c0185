#!/usr/bin/env bash
# The registration flow end to end through the appliance (`arkiosk run`): with the
# pointer calibrated first (`calibrate pointer --live --save` against the emulated
# tracker), the emulated buttons open the menu, go down to "Register object" and start
# it; the emulated pointer's tip is held on each of the real table's four landmarks in
# turn (hil/trajectories/register-table.json, 3.5 s at another angle each time) and OK captures
# each touch; OK accepts the verdict. The truth is the table scene's: the table at
# (0, 0.6, 0) m, level. The stored pose must be within 2 mm and 0.5 degrees of it, and
# the verdict screen (read back by tesseract) must call the fit good.
# usage: field_registration.sh ARKIOSK ARTIFACTS_DIR
set -u
source "$(dirname "$0")/../../tests/lib/cli_assert.sh"
source "$(dirname "$0")/scenario.sh"
begin_scenario "$1" "$2"

write_run_config "$dir/arkiosk.toml" "$dir" table 1280 720 <<TOML
object = "table"
TOML
run 0 "the pointer is calibrated first, against the emulated tracker's pivot" -- \
  "$emulate" -- "$arkiosk" --config "$dir/arkiosk.toml" calibrate pointer --live 3 --save
test -s "$dir/state/pointer.json" && echo "ok: the pointer calibration was stored" || {
  echo "FAIL: no pointer calibration stored"; failures=$((failures + 1)); }

# Times on the emulator's clock (the trajectory's t = 0, arkiosk-emulate's start), so that each OK lands in the
# middle of its hold however long the appliance took to start: the holds are at 0-13.5,
# 14-17.5, 18-21.5 and 22-25.5 s, and the menu is walked to the flow at 8-9.8 s, once the
# buttons are open (1-2 s after the start here, about 5 s beside a heavy neighbour).
CLOCK=emulator write_presses "$dir/presses.json" "ok 8.0" "select:registration 8.6 0.6" "ok 11.75" "ok 15.75" \
  "ok 19.75" "ok 23.75" "ok 26.0" "back 26.7"
trajectory="$here/../trajectories/register-table.json"
run 0 "the appliance registers the table from its menu on the emulated devices" -- \
  "$emulate" --camera table --trajectory "$trajectory" -- umockdev-wrapper "$arkiosk" --config "$dir/arkiosk.toml" --events "$dir/events.jsonl" \
  run --max-s 60 --snapshot-dir "$dir" --snapshot verdict=verdict+1 --snapshot after=verdict+3.5 --exit-after-snapshots \
  --test-emulate-buttons "$dir/presses.json" --test-emulate-tracker "$trajectory"
cp "$out" "$dir/run.json"
buttons_ran_on "$out"
cp "$err" "$dir/run.log"
event_true "$dir/events.jsonl" "of('error') == []" "no error (a press due before the buttons opened would be one)"
event_true "$dir/events.jsonl" "sorted(x['index'] for x in of('landmark_touched')) == [0, 1, 2, 3]" \
  "each of the four landmarks was touched, once"
event_true "$dir/events.jsonl" "[x['verdict'] for x in of('calibration_result', flow='registration')] == ['good']" \
  "the registration was solved once, and judged good"
event_true "$dir/events.jsonl" "len(of('calibration_accepted', flow='registration')) == 1 and of('state_saved', name='object')[0]['path'] == '$dir/state/object.json'" \
  "the accepted registration was saved, to object.json"
PYTHONPATH="$here" /usr/bin/python3 - "$dir/state/object.json" "$here/../scenes/table.json" >"$dir/check.json" <<'PY'
import json, math, sys
import numpy as np
from truth import pose
stored = json.load(open(sys.argv[1]))["data"]["transform"]
table = next(o for o in json.load(open(sys.argv[2]))["real"] if o["name"] == "table")
R_true, t_true = pose(table["pose_in_world"])
R_got, t_got = pose(stored)
angle = math.degrees(math.acos(max(-1.0, min(1.0, (np.trace(R_true.T @ R_got) - 1) / 2))))
print(json.dumps({"translation_m": list(t_got), "error_mm": 1e3 * float(np.linalg.norm(t_got - t_true)),
                  "error_deg": angle}))
PY
cat "$dir/check.json"
json_true "$dir/check.json" "j['error_mm'] < 2.0 and j['error_deg'] < 0.5" \
  "the stored pose is the table's within 2 mm and 0.5 degrees"
event_true "$dir/events.jsonl" "(r := of('calibration_result', flow='registration')[0]) and [(x['title'], x['body'], x['legend']) for x in of('menu_screen', screen='verdict')][:1] == [('Register object', [f\"FRE {r['figures']['fre_m'] * 1e3:.2f} mm: good\", r['message']], 'OK: accept  Back: reject')]" \
  "the verdict screen says it whole: the figure and its verdict, the solver's message, OK to accept"
screen_reads "$dir/verdict.png" '*Register object*good*accept*' "the verdict screen reads the fit as good, OK to accept"
finish
