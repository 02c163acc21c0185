#!/usr/bin/env bash
# `arkiosk camera list|grab` as a user runs them. This machine has no camera, so list
# says so and exits 0, and grabbing from libcamera fails clearly. A sequence recorded by
# `render show` replays as a camera: grab --skip 3 gives back frame 3, pixel for pixel.
# A shared camera written by another process (shared_camera_writer, standing in for
# arkiosk-emulate) grabs as --source shm:NAME and as --source emulated; its writer
# closing or dying, and the emulated source without an emulator, fail clearly.
# usage: camera_cli_test.sh ARKIOSK DATA_DIR [libcamera] SHARED_CAMERA_WRITER
#        (libcamera: whether the backend is built)
set -u
arkiosk=$1
data=$2/render
with_libcamera=${3:-}
shm_writer=$4
source "$(dirname "$0")/../lib/cli_assert.sh"
lib="$(cd "$(dirname "$0")/../lib" && pwd)"
work=$(mktemp -d)
shm=/arkiosk-cli-test-$$
writer_pid=
trap 'rm -rf "$out" "$err" "$work"; [ -n "$writer_pid" ] && kill -9 "$writer_pid" 2>/dev/null; rm -f "/dev/shm$shm"' EXIT

run 0 "camera --help" -- "$arkiosk" camera --help
help_true "$out" "s['Subcommands'] == {'list', 'grab'}" "lists grab, beside list"
if [ -n "$with_libcamera" ]; then
  run 0 "camera list with no camera attached" -- "$arkiosk" camera list
  json_true "$out" "j == []" "prints an empty JSON list"
  says "$err" "no camera is attached: libcamera found none" "and says so"
  run 1 "grab from libcamera with no camera" -- "$arkiosk" camera grab --source libcamera --out "$work/x.png"
  says "$err" "no camera is attached (libcamera found none)" "says there is none"
  run 1 "grab from an unknown libcamera id" -- "$arkiosk" camera grab --source libcamera:imx477 --out "$work/x.png"
  says "$err" "no camera is attached (libcamera found none)" "says there is none"
else
  run 1 "camera list without libcamera" -- "$arkiosk" camera list
  says "$err" "built without libcamera support (install libcamera-dev, configure with -DARKIOSK_WITH_LIBCAMERA=ON)" \
    "says the build lacks it"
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
says "$err" "$work/none.mkv: no such file" "names the file"
run 1 "an unknown source is refused" -- "$arkiosk" camera grab --source webcam --out "$work/x.png"
says "$err" "camera source 'webcam': give libcamera, libcamera:ID, file (camera.file), file:PATH, shm (camera.shm), shm:NAME or emulated" \
  "naming the choices, shm and emulated among them"

# A shared camera in another process. The writer says "ready" once the channel exists.
start_writer() {
  "$shm_writer" "$shm" "$1" 32x24 100 >"$work/writer.out" 2>&1 &
  writer_pid=$!
  for _ in $(seq 100); do said "$work/writer.out" ready && return; sleep 0.05; done
  echo "FAIL: the shared camera writer did not start"; cat "$work/writer.out"; failures=$((failures + 1))
}
start_writer rgb24
run 0 "grab from a shared camera" -- "$arkiosk" camera grab --source "shm:$shm" --skip 2 --out "$work/shm.png"
json_true "$out" "j['format'] == 'RGB24' and j['width'] == 32 and j['height'] == 24 and j['sequence'] >= 2 and j['source'].startswith('shm $shm')" \
  "reports an RGB24 32x24 frame from the shared camera"
python3 - "$work/shm.png" "$lib" <<'PY' && echo "ok: the grabbed frame is the writer's picture, pixel for pixel" || { echo "FAIL: shared camera pixels"; failures=$((failures + 1)); }
import sys
sys.path.insert(0, sys.argv[2])
from png_rows import rows
got = rows(sys.argv[1])
want = [[((8 * x) % 256, (8 * y) % 256, 200) for x in range(32)] for y in range(24)]
assert [list(r) for r in got] == want, "differs from the written picture"
PY
run 0 "grab the emulated camera the emulator names" -- env ARKIOSK_EMULATED_CAMERA="$shm" "$arkiosk" camera grab --source emulated --out "$work/emulated.png"
json_true "$out" "j['width'] == 32 and j['format'] == 'RGB24'" "reads the same shared camera"
kill -TERM "$writer_pid"; wait "$writer_pid"; writer_pid=
run 1 "grab after the writer closed" -- "$arkiosk" camera grab --source "shm:$shm" --out "$work/x.png"
says "$err" "no shared camera '$shm': is arkiosk-emulate --camera running?" "says there is none, and what would make one"

start_writer nv12
run 0 "grab NV12 from a shared camera" -- "$arkiosk" camera grab --source "shm:$shm" --out "$work/nv12.png"
json_true "$out" "j['format'] == 'NV12' and j['width'] == 32" "reports an NV12 frame"
dead_pid=$writer_pid  # the message names it
kill -KILL "$writer_pid"; wait "$writer_pid" 2>/dev/null; writer_pid=
run 1 "grab after the writer died" -- "$arkiosk" camera grab --source "shm:$shm" --out "$work/x.png"
says "$err" "shared camera '$shm': its writer (pid $dead_pid) is gone; start arkiosk-emulate --camera again" \
  "says the writer is gone"
rm -f "/dev/shm$shm"

run 1 "the emulated camera outside the emulator" -- env -u ARKIOSK_EMULATED_CAMERA "$arkiosk" camera grab --source emulated --out "$work/x.png"
says "$err" "camera source 'emulated': ARKIOSK_EMULATED_CAMERA is not set; run arkiosk under \`arkiosk-emulate --camera SCENE\`, or give --source shm:NAME" \
  "says to run under the emulator"
run 1 "a shared camera name without its slash" -- "$arkiosk" camera grab --source shm:cam --out "$work/x.png"
says "$err" "shared camera name 'cam': give '/' then 1 to 254 characters without '/', such as /arkiosk-cam-1234" \
  "says what a name looks like"
printf '[camera]\nsource = "shm"\n' >"$work/shm.toml"
run 1 "camera.source shm without camera.shm" -- "$arkiosk" --config "$work/shm.toml" camera grab --out "$work/x.png"
says "$err" "camera source 'shm': camera.shm is empty; give the shared camera's name, such as /arkiosk-cam-1234, or --source shm:NAME" \
  "names the key to set"
printf '[camera]\nsource = "shm"\nshm = "%s"\n' "$shm" >"$work/shm.toml"
run 1 "camera.shm naming no camera" -- "$arkiosk" --config "$work/shm.toml" camera grab --out "$work/x.png"
says "$err" "no shared camera '$shm': is arkiosk-emulate --camera running?" "opens the configured name"

# Camera buffers from a display that has none to give: refused before libcamera is asked,
# naming the display and the setting to change.
printf '[camera]\nsource = "libcamera"\nbuffers = "display"\n' >"$work/buffers.toml"
run 1 "camera.buffers = display on the headless display" -- "$arkiosk" --config "$work/buffers.toml" \
  render show --display headless --scene table --camera libcamera --frames 1
says "$err" "camera.buffers = \"display\": headless 1280x720 has no buffers of its own to give the camera; set camera.buffers = \"camera\" for the camera's own memory" \
  "names the display that has no buffers, and the setting to change"

finish
