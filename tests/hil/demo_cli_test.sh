#!/usr/bin/env bash
# The README's first command's job: `arkiosk demo --headless --out DIR` plays the paper's
# figures on the emulated devices and must leave a PNG per figure and an MP4 per scene,
# each a real image or video of the run's size, and say where they are.
# usage: demo_cli_test.sh ARKIOSK ARTIFACTS_DIR
set -u
arkiosk=$1
artifacts=$2
source "$(dirname "$0")/../lib/cli_assert.sh"
rm -rf "$artifacts"
mkdir -p "$artifacts"
events=$artifacts/events.jsonl
run 0 "the demo plays every scene" -- "$arkiosk" --events "$events" demo --headless --out "$artifacts"
cat "$out"
json_true "$out" "j['ok'] and sorted(j['figures']) == ['fig-4.1', 'fig-5.1', 'fig-5.2', 'fig-6.1', 'fig-6.2']" \
  "it names the five figures"
json_true "$out" "sorted(j['videos']) == ['doorway', 'table', 'wall']" "and a video per scene"
python3 - "$out" <<'PY' && echo "ok: each figure is a 1280x720 PNG and each video holds frames" || { echo "FAIL: the files"; failures=$((failures + 1)); }
import json, os, struct, sys
j = json.load(open(sys.argv[1]))
for name, path in j["figures"].items():
    with open(path, "rb") as f:
        head = f.read(24)
    assert head[:8] == b"\x89PNG\r\n\x1a\n", (name, "not a PNG")
    w, h = struct.unpack(">II", head[16:24])
    assert (w, h) == (1280, 720), (name, w, h)
for scene, path in j["videos"].items():
    assert os.path.getsize(path) > 20000, (scene, os.path.getsize(path))
PY
event_true "$events" "[x['scene'] for x in of('pointer_seeded')] == ['wall'] and of('calibration_in_use', scene='wall')[0]['sources']['pointer'] == 'stored'" \
  "the wall's run had the emulated pointer's calibration in its state, and used it"
finish
