#!/usr/bin/env bash
# Fault: a truncated or corrupt calibration document at start (issue 11). The real
# `arkiosk run` under arkiosk-emulate (the table scene, the tracker plugged in) starts on a
# state directory where
#   pointer.json  is the newer of two saved pointer calibrations, cut to half its bytes
#                 (pointer.prev.json, the one before it, is whole: the last good one);
#   camera.json   is not JSON at all, and has no earlier version.
# It must come up, set both aside (the bytes kept as they were, nothing deleted), put the
# last good pointer back and use it, fall back to the scene's camera, say so in its event
# stream (--events) and in a red band on screen (read back by OCR), and find nothing to
# set aside when it starts again.
# usage: corrupt_state_test.sh ARKIOSK ARKIOSK_EMULATE PIVOT_DIR ARTIFACTS_DIR
set -u
arkiosk=$1
emulate=$2
pivot=$3
artifacts=$4
source "$(dirname "$0")/../lib/cli_assert.sh"
source "$(dirname "$0")/../lib/run_config.sh"
work=$(mktemp -d)
trap 'rm -rf "$work" "$out" "$err"' EXIT
mkdir -p "$artifacts" "$work/frames"
state=$work/state

# Two pointer calibrations through the real verb: the second save keeps the first as
# pointer.prev.json.
run 0 "a first pointer calibration is saved" -- "$arkiosk" calibrate pointer \
  --poses "$pivot/pivotCalibrationData.txt" --units mm --save --state-dir "$state"
run 0 "a second one replaces it" -- "$arkiosk" calibrate pointer \
  --poses "$pivot/pivotCalibrationDataWithOutliers.txt" --units mm --robust --save --state-dir "$state"
[ -f "$state/pointer.prev.json" ] && echo "ok: the first is kept as pointer.prev.json" \
  || { echo "FAIL: no pointer.prev.json after the second save"; failures=$((failures + 1)); }
cp "$state/pointer.prev.json" "$work/last-good.json"
size=$(stat -c %s "$state/pointer.json")
truncate -s $((size / 2)) "$state/pointer.json"
cp "$state/pointer.json" "$work/torn.json"
printf 'not a calibration\n' >"$state/camera.json"
echo "pointer.json cut from $size to $((size / 2)) bytes; camera.json holds 18 bytes of text"

write_headless_run_config "$work/arkiosk.toml" "$state" "$work/frames"

start() {  # NAME: runs the appliance until its 10th frame is on screen, then stops it (NAME.log, NAME.jsonl)
  rm -f "$work"/frames/*.png
  "$emulate" --camera table -- "$arkiosk" --config "$work/arkiosk.toml" --events "$work/$1.jsonl" run >"$out" 2>"$work/$1.log" &
  local pid=$! 
  for _ in $(seq 1 1200); do
    [ -e "$work/frames/f-00010.png" ] && break
    kill -0 "$pid" 2>/dev/null || break
    sleep 0.1
  done
  kill -TERM "$pid" 2>/dev/null
  wait "$pid"
}
start first
rc=$?
[ "$rc" -eq 0 ] && echo "ok: it came up and stopped cleanly (exit 0)" || { echo "FAIL: exit $rc"; tail -20 "$work/first.log"; failures=$((failures + 1)); }
cp "$work/first.log" "$work/first.jsonl" "$artifacts/"
echo "--- what the log said, for people:"
grep "calibration:" "$work/first.log" | sed 's/^.*\] //'
echo "---"
last_good_ns=$(python3 -c "import json, sys; print(json.load(open(sys.argv[1]))['saved_unix_ns'])" "$work/last-good.json")
first=$work/first.jsonl
event_true "$first" "[(x['name'], x['restored'], x['restored_saved_unix_ns']) for x in of('state_set_aside', name='pointer')] == [('pointer', True, $last_good_ns)]" \
  "the torn pointer document was set aside, once, and its last good version (saved at $last_good_ns) put back"
event_true "$first" "[(x['restored'], x['restored_saved_unix_ns']) for x in of('state_set_aside', name='camera')] == [(False, None)]" \
  "the corrupt camera document was set aside, with no earlier version to put back"
event_true "$first" "len(of('state_set_aside')) == 2" "and nothing else was set aside"
event_true "$first" "[x['sources']['pointer'] for x in of('calibration_in_use')] == ['stored'] and of('calibration_in_use')[0]['pointer_tip_mm'] > 0" \
  "the appliance runs on the last good pointer"
event_true "$first" "[x['sources']['camera'] for x in of('calibration_in_use')] == ['scene']" "and on the scene's camera"
event_true "$first" "len(of('calibration_in_use')[0]['incidents']) == 2 and len(of('error', module='run')) == 2" \
  "both are incidents, reported as errors"

# Nothing lost: the bad bytes are kept, the last good document is back in place.
torn_aside=$(ls "$state"/pointer.json.corrupt-* 2>/dev/null | head -1)
camera_aside=$(ls "$state"/camera.json.corrupt-* 2>/dev/null | head -1)
[ -n "$torn_aside" ] && cmp -s "$torn_aside" "$work/torn.json" && echo "ok: the torn pointer is kept, byte for byte, as $(basename "$torn_aside")" \
  || { echo "FAIL: the torn pointer document was not kept as it was"; ls -la "$state"; failures=$((failures + 1)); }
[ -n "$camera_aside" ] && cmp -s "$camera_aside" <(printf 'not a calibration\n') && echo "ok: the corrupt camera document is kept as $(basename "$camera_aside")" \
  || { echo "FAIL: the corrupt camera document was not kept"; failures=$((failures + 1)); }
cmp -s "$state/pointer.json" "$work/last-good.json" && echo "ok: pointer.json is the last good document again" \
  || { echo "FAIL: pointer.json is not the last good document"; failures=$((failures + 1)); }
[ ! -e "$state/camera.json" ] && echo "ok: no camera.json is left in place" || { echo "FAIL: camera.json is still there"; failures=$((failures + 1)); }

# What the screen said: the band's lines whole from the events, and read back by OCR.
event_true "$first" "sorted(of('calibration_in_use')[0]['incidents']) == ['camera.json was unusable: set aside, no good version to use', 'pointer.json was unusable: set aside, its last good version in use'] and set(of('calibration_in_use')[0]['incidents']) <= set(of('frame_presented', frame=10)[0]['banner'])" \
  "the 10th frame's red band says, whole, 'pointer.json was unusable: set aside, its last good version in use' and 'camera.json was unusable: set aside, no good version to use'"
# What the screen said, read back by OCR from the 10th frame.
cp "$work/frames/f-00010.png" "$artifacts/corrupt-state.png" 2>/dev/null
text=$(OMP_THREAD_LIMIT=1 tesseract "$work/frames/f-00010.png" stdout -l eng --psm 3 2>/dev/null | tr '\n' ' ' | tr -s ' ')
echo "the screen reads: $text"
for phrase in "pointer.json was unusable" "its last good version in use" \
              "camera.json was unusable" "no good version to use"; do
  case "$text" in
    *"$phrase"*) echo "ok: the screen says '$phrase'" ;;
    *) echo "FAIL: the screen does not say '$phrase'"; failures=$((failures + 1)) ;;
  esac
done

# A second start: nothing more is set aside, and the pointer is still the last good one.
start second
rc=$?
[ "$rc" -eq 0 ] && echo "ok: the second start stopped cleanly" || { echo "FAIL: second start exit $rc"; failures=$((failures + 1)); }
second=$work/second.jsonl
cp "$second" "$artifacts/"
event_true "$second" "of('state_set_aside') == [] and of('calibration_in_use')[0]['incidents'] == []" \
  "the second start found nothing to set aside"
event_true "$second" "[x['sources']['pointer'] for x in of('calibration_in_use')] == ['stored']" "and ran on the restored pointer"
[ "$(ls "$state"/*.corrupt-* | wc -l)" -eq 2 ] && echo "ok: still exactly two documents set aside" \
  || { echo "FAIL: $(ls "$state"/*.corrupt-* | wc -l) documents set aside"; failures=$((failures + 1)); }
finish
