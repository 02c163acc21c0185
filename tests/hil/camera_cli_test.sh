#!/usr/bin/env bash
# The real arkiosk process reads the emulated camera that arkiosk-emulate serves over
# shared memory (--source emulated), riding on the emulated tracker's camera receiver.
# usage: camera_cli_test.sh ARKIOSK ARKIOSK_EMULATE
set -u
arkiosk=$1
emulate=$2
source "$(dirname "$0")/../lib/cli_assert.sh"
src=$(cd "$(dirname "$0")/../.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work" "$out" "$err"' EXIT

run 0 "grab a frame of the emulated table scene" -- "$emulate" --camera table -- \
  "$arkiosk" camera grab --source emulated --skip 2 --out "$work/grab.png"
json_true "$out" "j['width'] == 1280 and j['height'] == 720 and j['source'].startswith('shm /arkiosk-cam-')" \
  "1280x720 from the shared camera"
# The shared camera's name holds the emulator's pid: the grab's JSON names it.
shm=$(python3 -c "import json, sys; print(json.load(open(sys.argv[1]))['source'].split()[1])" "$out")
says "$err" "arkiosk-emulate: camera 1280x720 at 30 Hz on $shm, riding on the camera receiver" \
  "the camera rides on the rig's camera receiver"
run 0 "grab the doorway scene" -- "$emulate" --camera doorway -- \
  "$arkiosk" camera grab --source emulated --out "$work/doorway.png"

# The truth: the renderer's own picture of the scene from the scene's camera pose, where
# the rig puts the camera at t = 0 (the table's trajectory holds the camera still).
# Away from the virtual objects drawn on top, the pixels agree.
run 0 "render the table scene" -- "$arkiosk" render frame --scene table --mode none --out "$work/render.png"
python3 - "$(dirname "$0")/../lib" "$work" <<'PY' >"$work/agree.json"
import json, sys
sys.path.insert(0, sys.argv[1])
import png_rows
def agree(a, b):
    a, b = png_rows.rows(a), png_rows.rows(b)
    same = sum(max(abs(p[i] - q[i]) for i in range(3)) <= 2 for ra, rb in zip(a, b) for p, q in zip(ra, rb))
    return same / (len(a) * len(a[0]))
w = sys.argv[2]
print(json.dumps({"table": agree(w + "/grab.png", w + "/render.png"),
                  "doorway": agree(w + "/doorway.png", w + "/render.png")}))
PY
cat "$work/agree.json"
json_true "$work/agree.json" "j['table'] > 0.75" "the grabbed table frame is the scene from its camera pose"
json_true "$work/agree.json" "j['doorway'] < 0.3" "and the doorway frame is not"

run 2 "an unknown camera scene is refused" -- "$emulate" --camera nowhere -- "$arkiosk" camera list
# Where it looks: the installed scenes, then the sources' (arkiosk-emulate is built to run from the tree).
says "$err" "arkiosk-emulate: --camera: no scene 'nowhere': not a file, and not a scene name (table, doorway, wall, carry) in /usr/share/arkiosk/scenes, $src/hil/scenes" \
  "naming it"
run 1 "the emulated source without arkiosk-emulate" -- "$arkiosk" camera grab --source emulated --out "$work/x.png"
says "$err" "camera source 'emulated': ARKIOSK_EMULATED_CAMERA is not set; run arkiosk under \`arkiosk-emulate --camera SCENE\`, or give --source shm:NAME" \
  "says how to get one"
finish
