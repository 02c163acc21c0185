#!/usr/bin/env bash
# `arkiosk camera list|grab` as a user runs them. This machine has no camera, so list
# says so and exits 0, and grabbing from libcamera fails clearly. A sequence recorded by
# `render show` replays as a camera: grab --skip 3 gives back frame 3, pixel for pixel.
# usage: camera_cli_test.sh ARKIOSK DATA_DIR [libcamera]   (whether the backend is built)
set -u
arkiosk=$1
data=$2/render
with_libcamera=${3:-}
source "$(dirname "$0")/../lib/cli_assert.sh"
lib="$(cd "$(dirname "$0")/../lib" && pwd)"
work=$(mktemp -d)
trap 'rm -rf "$out" "$err" "$work"' EXIT

run 0 "camera --help" -- "$arkiosk" camera --help
contains "$out" "grab" "lists grab"
if [ -n "$with_libcamera" ]; then
  run 0 "camera list with no camera attached" -- "$arkiosk" camera list
  json_true "$out" "j == []" "prints an empty JSON list"
  contains "$err" "no camera is attached" "and says so"
  run 1 "grab from libcamera with no camera" -- "$arkiosk" camera grab --source libcamera --out "$work/x.png"
  contains "$err" "no camera" "says there is none"
  run 1 "grab from an unknown libcamera id" -- "$arkiosk" camera grab --source libcamera:imx477 --out "$work/x.png"
  contains "$err" "no camera" "says there is none"
else
  run 1 "camera list without libcamera" -- "$arkiosk" camera list
  contains "$err" "built without libcamera support" "says the build lacks it"
fi

run 0 "record a sequence with render show" -- "$arkiosk" render show --scene "$data/scene.json" \
  --display headless --frames 6 --spin 10 --frames-out "$work/rec/f-%04d.png"
run 0 "grab frame 3 of the recording" -- "$arkiosk" camera grab --source "file:$work/rec/f-%04d.png" \
  --skip 3 --out "$work/grabbed.png"
json_true "$out" "j['sequence'] == 3 and j['width'] == 320 and j['format'] == 'RGB24'" "reports frame 3, 320 wide, RGB"
python3 - "$work/rec/f-0003.png" "$work/grabbed.png" "$work/rec/f-0002.png" "$lib" <<'PY' && echo "ok: the grabbed frame is frame 3, pixel for pixel" || { echo "FAIL: grabbed pixels"; failures=$((failures + 1)); }
import sys
sys.path.insert(0, sys.argv[4])
from png_rows import rows
recorded, grabbed, other = (rows(p) for p in sys.argv[1:4])
assert grabbed == recorded, "differs from frame 3"
assert grabbed != other, "the frames do not differ: the test would not see a wrong frame"
PY
run 1 "grab from a missing file" -- "$arkiosk" camera grab --source "file:$work/none.mkv" --out "$work/x.png"
contains "$err" "none.mkv: no such file" "names the file"
run 1 "an unknown source is refused" -- "$arkiosk" camera grab --source webcam --out "$work/x.png"
contains "$err" "give libcamera, libcamera:ID, file" "naming the choices"

finish
