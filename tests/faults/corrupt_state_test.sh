#!/usr/bin/env bash
# Fault: a truncated or corrupt calibration document at start (issue 11). The real
# `arkiosk run` under arkiosk-emulate (the table scene, the tracker plugged in) starts on a
# state directory where
#   pointer.json  is the newer of two saved pointer calibrations, cut to half its bytes
#                 (pointer.prev.json, the one before it, is whole: the last good one);
#   camera.json   is not JSON at all, and has no earlier version.
# It must come up, set both aside (the bytes kept as they were, nothing deleted), put the
# last good pointer back and use it, fall back to the scene's camera, say so in the log
# and in a red band on screen (read back by OCR), and find nothing to set aside when it
# starts again.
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

start() {  # LOG: runs the appliance until its 10th frame is on screen, then stops it
  rm -f "$work"/frames/*.png
  "$emulate" --camera table -- "$arkiosk" --config "$work/arkiosk.toml" run >"$out" 2>"$1" &
  local pid=$! 
  for _ in $(seq 1 1200); do
    [ -e "$work/frames/f-00010.png" ] && break
    kill -0 "$pid" 2>/dev/null || break
    sleep 0.1
  done
  kill -TERM "$pid" 2>/dev/null
  wait "$pid"
}
start "$work/first.log"
rc=$?
[ "$rc" -eq 0 ] && echo "ok: it came up and stopped cleanly (exit 0)" || { echo "FAIL: exit $rc"; tail -20 "$work/first.log"; failures=$((failures + 1)); }
cp "$work/first.log" "$artifacts/first.log"
echo "--- what the log said:"
grep "calibration:" "$work/first.log" | sed 's/^.*\] //'
echo "---"
contains "$work/first.log" "calibration: pointer.json was unusable (" "the log names the torn pointer document and why"
contains "$work/first.log" "the last good version, saved " "and says its last good version was put back, with its date"
contains "$work/first.log" "calibration: camera.json was unusable (" "the log names the corrupt camera document"
contains "$work/first.log" "no earlier version to put back" "and says there was no earlier version of it"
contains "$work/first.log" "calibration: pointer: stored (tip " "the appliance runs on the last good pointer"
contains "$work/first.log" "calibration: camera: not calibrated; using the scene's camera" "and on the scene's camera"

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
start "$work/second.log"
rc=$?
[ "$rc" -eq 0 ] && echo "ok: the second start stopped cleanly" || { echo "FAIL: second start exit $rc"; failures=$((failures + 1)); }
if grep -q "was unusable" "$work/second.log"; then
  echo "FAIL: the second start set something aside"; grep "was unusable" "$work/second.log"; failures=$((failures + 1))
else
  echo "ok: the second start found nothing to set aside"
fi
contains "$work/second.log" "calibration: pointer: stored (tip " "and ran on the restored pointer"
[ "$(ls "$state"/*.corrupt-* | wc -l)" -eq 2 ] && echo "ok: still exactly two documents set aside" \
  || { echo "FAIL: $(ls "$state"/*.corrupt-* | wc -l) documents set aside"; failures=$((failures + 1)); }
finish
