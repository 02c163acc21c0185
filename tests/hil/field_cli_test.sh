#!/usr/bin/env bash
# The real arkiosk process calibrates the pointer from its field menu: the emulated GPIO
# chip and tracker are loaded into it by the test-only options (under umockdev-wrapper),
# and the camera is arkiosk-emulate's, over shared memory. Buttons with 5 ms of contact
# bounce open the menu, start the pointer flow, accept its verdict and close the menu;
# the stored tip must be the trajectory's (0, 0, 150) mm within 1 mm.
# usage: field_cli_test.sh ARKIOSK ARKIOSK_EMULATE TRAJECTORIES_DIR
set -u
arkiosk=$1
emulate=$2
trajectories=$3
source "$(dirname "$0")/../lib/cli_assert.sh"
work=$(mktemp -d)
trap 'rm -rf "$work" "$out" "$err"' EXIT

cat >"$work/arkiosk.toml" <<TOML
[state]
dir = "$work/state"
[menu]
countdown_s = 1.0
TOML
# Times from when the process's button driver has opened its four lines (the emulation
# waits for that before it plays the script).
cat >"$work/presses.json" <<'JSON'
{"presses": [
  {"button": "ok",   "at_s": 1.0,  "hold_ms": 80, "bounce_ms": 5},
  {"select": "pointer", "at_s": 1.6, "every_s": 0.6, "hold_ms": 80, "bounce_ms": 5},
  {"button": "ok",   "at_s": 15.0, "hold_ms": 80, "bounce_ms": 5},
  {"button": "back", "at_s": 16.0, "hold_ms": 80, "bounce_ms": 5}
]}
JSON

run 0 "a pointer calibration from the field menu, buttons and tracker emulated in the process" -- \
  "$emulate" --camera table -- umockdev-wrapper "$arkiosk" --config "$work/arkiosk.toml" --events "$work/events.jsonl" calibrate field \
  --camera emulated --display headless --video "$work/field.mp4" --max-s 60 \
  --test-emulate-buttons "$work/presses.json" --test-emulate-tracker "$trajectories/pivot-calibration.json"
cat "$out"
event_true "$work/events.jsonl" "[x['tracker'].endswith('pivot-calibration.json') for x in of('test_emulation')] == [True]" \
  "the process says it runs emulated devices"
event_true "$work/events.jsonl" "[x['verdict'] for x in of('calibration_result', flow='pointer')] == ['good'] and len(of('calibration_accepted', flow='pointer')) == 1 and of('state_saved', name='pointer')[0]['path'].endswith('/state/pointer.json')" \
  "the pointer was solved, judged good, accepted and saved to pointer.json"
json_true "$out" "j['ended'] == 'menu closed' and j['accepted'] == ['pointer']" "it ended when Back closed the menu"
json_true "$out" "j['button_events'] in (9, 10)" "5 presses and 4 releases (Back's comes after the menu closed), once each, through the real libgpiod"
python3 - "$work/state/pointer.json" >"$work/tip.json" <<'PY'
import json, math, sys
tip = json.load(open(sys.argv[1]))["data"]["tip_in_receiver_m"]
print(json.dumps({"tip_mm": [1e3 * v for v in tip],
                  "error_mm": 1e3 * math.dist(tip, [0.0, 0.0, 0.15])}))
PY
cat "$work/tip.json"
json_true "$work/tip.json" "j['error_mm'] < 1.0" "the stored tip is the trajectory's within 1 mm"
test -s "$work/field.mp4" && echo "ok: the menu's video was written" || { echo "FAIL: no video"; failures=$((failures + 1)); }

run 1 "without umockdev's preload the emulation says what is missing" -- \
  "$arkiosk" --config "$work/arkiosk.toml" calibrate field --camera emulated --display headless \
  --test-emulate-buttons "$work/presses.json"
says "$err" "the emulated GPIO chip needs umockdev's preload: run this program as 'umockdev-wrapper PROGRAM' (or with LD_PRELOAD=libumockdev-preload.so.0)" \
  "the message names umockdev"
run 1 "a bad button script is named" -- umockdev-wrapper "$arkiosk" --config "$work/arkiosk.toml" calibrate field \
  --test-emulate-buttons "$trajectories/pivot-calibration.json"
says "$err" "$trajectories"'/pivot-calibration.json: not a button script: want {"presses": [{"button": "ok", "at_s": 1.0, "hold_ms": 80, "bounce_ms": 5}, ...]}' \
  "the message says what the file should be"
echo '{"presses": [{"button": "ok", "at_s": 1, "hold": 500}]}' >"$work/typo.json"
run 1 "an unknown key in a press is named" -- umockdev-wrapper "$arkiosk" --config "$work/arkiosk.toml" calibrate field \
  --test-emulate-buttons "$work/typo.json"
says "$err" "$work/typo.json: presses[0]: unknown key 'hold' (button, at_s, hold_ms, bounce_ms)" "the message names the key"
run 1 "a trajectory origin that is not a time is named" -- env ARKIOSK_TRAJECTORY_ORIGIN_NS=soon \
  umockdev-wrapper "$arkiosk" --config "$work/arkiosk.toml" calibrate field \
  --test-emulate-buttons "$work/presses.json" --test-emulate-tracker "$trajectories/pivot-calibration.json"
says "$err" "ARKIOSK_TRAJECTORY_ORIGIN_NS='soon': expected CLOCK_MONOTONIC nanoseconds, not later than now" \
  "the message names the variable and its value"
echo '{"clock": "later", "presses": []}' >"$work/clock.json"
run 1 "an unknown clock is named" -- umockdev-wrapper "$arkiosk" --config "$work/arkiosk.toml" calibrate field \
  --test-emulate-buttons "$work/clock.json"
says "$err" "$work/clock.json: clock: 'open' or 'emulator'" "the message gives the two clocks"
echo '{"clock": "emulator", "presses": [{"button": "ok", "at_s": 1.0}]}' >"$work/early.json"
run 1 "the emulator's clock without an emulator is refused" -- env -u ARKIOSK_TRAJECTORY_ORIGIN_NS \
  umockdev-wrapper "$arkiosk" --config "$work/arkiosk.toml" calibrate field --test-emulate-buttons "$work/early.json"
says "$err" "$work/early.json: clock 'emulator' needs arkiosk-emulate or a tracker trajectory (--test-emulate-tracker)" \
  "the message says what gives that clock"
# A press at 0 s on the emulator's clock was due before the buttons could open (1-2 s
# after arkiosk-emulate starts): none is played, and the event stream says why.
echo '{"clock": "emulator", "presses": [{"button": "ok", "at_s": 0.0}, {"button": "down", "at_s": 30.0}]}' \
  >"$work/too-early.json"
run 0 "a press due before the buttons opened is an error, and none is played" -- \
  "$emulate" --camera table -- umockdev-wrapper "$arkiosk" --config "$work/arkiosk.toml" --events "$work/early.jsonl" \
  calibrate field --camera emulated --display headless --max-s 3 --test-emulate-buttons "$work/too-early.json"
event_true "$work/early.jsonl" "[x['message'].split(' was due')[0] for x in of('error')] == [\"button script: presses[0] at 0.0 s on the emulator's clock\"] and of('menu_command') == [] and {x['screen'] for x in of('menu_screen')} <= {'closed'}" \
  "one error names the press, and no press reached the menu"
finish
