#!/usr/bin/env bash
# On-board check of the KMS display (docs/display.md): renders a scene to the box's
# video output for a number of frames, checks that it ran and that every frame was
# flipped, and prints the flip statistics. Then look at the screen: what to check by eye
# is printed at the end. Needs the board (a /dev/dri/card*), no desktop on that card.
#
# usage: hil/display/kms_check.sh --scene FILE [--arkiosk PATH] [--frames N] [-- VERB ARGS...]
#   e.g. hil/display/kms_check.sh --scene /usr/share/arkiosk/scenes/fig-5-1.json -- --connector HDMI-A-1
# Exit: 0 ran and flipped every frame, 1 failed, 2 usage.
set -u

arkiosk=arkiosk
scene=""
frames=300
usage() { sed -n '2,9p' "$0" | sed 's/^# \{0,1\}//'; }
while [ $# -gt 0 ]; do
  case $1 in
    --scene) scene=${2:-}; shift 2 ;;
    --arkiosk) arkiosk=${2:-}; shift 2 ;;
    --frames) frames=${2:-}; shift 2 ;;
    --help | -h) usage; exit 0 ;;
    --) shift; break ;;
    *) echo "kms_check: unknown argument '$1'" >&2; usage >&2; exit 2 ;;
  esac
done
if [ -z "$scene" ] || ! [[ $frames =~ ^[1-9][0-9]*$ ]]; then
  echo "kms_check: --scene FILE is required and --frames must be a positive number" >&2
  exit 2
fi
[ -r "$scene" ] || { echo "kms_check: cannot read the scene $scene" >&2; exit 2; }
command -v "$arkiosk" >/dev/null || { echo "kms_check: no '$arkiosk' command (give --arkiosk PATH)" >&2; exit 2; }

# The board must have a KMS device, and no desktop may hold it (DRM master).
shopt -s nullglob
cards=(/dev/dri/card*)
if [ ${#cards[@]} -eq 0 ]; then
  echo "kms_check: no /dev/dri/card*: the KMS driver is not loaded on this board" >&2
  exit 1
fi
echo "== DRM devices: ${cards[*]}" >&2
for status in /sys/class/drm/card*-*/status; do
  echo "   $(basename "$(dirname "$status")"): $(cat "$status")" >&2
done
if command -v fuser >/dev/null && fuser "${cards[@]}" >/dev/null 2>&1; then
  echo "kms_check: warning: another process has a DRM device open (fuser ${cards[*]}):" \
       "a desktop or another arkiosk would hold DRM master and the mode set would fail" >&2
fi

# The run itself. The verb prints its result (with the flip statistics) as JSON on stdout.
out=$(mktemp)
trap 'rm -f "$out"' EXIT
echo "== $arkiosk render show --display kms --scene $scene --frames $frames --spin 2 $*" >&2
start=$(date +%s.%N)
"$arkiosk" render show --display kms --scene "$scene" --frames "$frames" --spin 2 "$@" >"$out"
rc=$?
end=$(date +%s.%N)
echo "== exit status $rc, $(awk -v a="$start" -v b="$end" 'BEGIN { printf "%.1f", b - a }') s" >&2
echo "== result:" >&2
cat "$out"
if [ $rc -ne 0 ]; then
  echo "kms_check: FAILED: render show exited $rc (its message is above)" >&2
  exit 1
fi

# The flip statistics, and every frame flipped. Names as in display::PresentStats.
if command -v python3 >/dev/null; then
  python3 - "$out" "$frames" <<'EOF' || { echo "kms_check: FAILED: see the statistics above" >&2; exit 1; }
import json, sys
text = open(sys.argv[1]).read()
want = int(sys.argv[2])
try:
    result = json.loads(text)
except ValueError as e:
    sys.exit(f"the result is not JSON: {e}")
def find(node, key):  # the statistics may sit anywhere in the result
    if isinstance(node, dict):
        if key in node: return node[key]
        for v in node.values():
            if (found := find(v, key)) is not None: return found
    return None
keys = ["frames", "interval_ms_mean", "interval_ms_max", "wait_ms_max", "late"]
stats = {k: find(result, k) for k in keys}
print("== flip statistics:", file=sys.stderr)
for k in keys:
    print(f"   {k:17} {stats[k] if stats[k] is not None else '(not reported)'}", file=sys.stderr)
if stats["frames"] is not None and stats["frames"] != want:
    sys.exit(f"{stats['frames']} frames flipped, {want} asked for")
if stats["interval_ms_mean"]:
    print(f"   mean rate         {1000.0 / stats['interval_ms_mean']:.2f} Hz", file=sys.stderr)
EOF
else
  echo "kms_check: no python3: read the statistics in the result above" >&2
fi
if [ -r /dev/kmsg ] && command -v dmesg >/dev/null; then
  echo "== kernel messages about DRM since boot (errors and warnings):" >&2
  dmesg --level=err,warn 2>/dev/null | grep -i -E 'drm|vc4|crtc|flip' | tail -n 10 >&2
fi

cat >&2 <<'EOF'
== check by eye (and note it in the board's test record):
   1. The scene filled the screen at the mode reported above, the right way up, and
      red is red (not blue: a swapped XRGB/XBGR format would show that).
   2. If the scene's aspect differs from the mode's: black bars of equal size on both
      sides (or top and bottom), nothing stretched.
   3. Motion was smooth: no tearing line, no stutter; "late" above is 0 or near it and
      the mean rate matches the mode's refresh.
   4. No flash of garbage or of an old frame at the start (the first commit sets the mode).
   5. After the run, the console came back (or the screen went dark), and a second run
      works straight after the first (buffers and the mode blob were freed).
   6. With the display cable out, the run fails with a message naming the connector.
EOF
exit 0
