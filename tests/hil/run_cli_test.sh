#!/usr/bin/env bash
# `arkiosk run`, the appliance, started with its tracker unplugged: arkiosk-emulate serves
# the emulated camera (the table scene) and a tracker that is plugged in PLUG_AT_S after the
# appliance starts. The real process must come up anyway, say "Tracker missing" on
# screen (read back from its frames by tesseract), pick the tracker up when it is
# plugged in (the frames after it no longer say so), and stop on SIGTERM (sent to the
# emulator, which passes it on) within the bound, exiting 0 with its summary. The bound
# is the appliance's: from the signal to its "exit" event (CLOCK_MONOTONIC, as the events
# are stamped), not the emulator's own teardown after it. Once the
# tracker is there, the camera's pose must come from its camera receiver. What the
# appliance did is read from its event stream (--events), what it showed by OCR.
# usage: run_cli_test.sh ARKIOSK ARKIOSK_EMULATE ARTIFACTS_DIR STOP_BOUND_S PLUG_AT_S
set -u
arkiosk=$1
emulate=$2
artifacts=$3
bound_s=$4
plug_s=$5
source "$(dirname "$0")/../lib/cli_assert.sh"
work=$(mktemp -d)
# Whatever happens, the events and the appliance's log stay beside the frames for a post-mortem.
trap 'cp -f "$work/events.jsonl" "$artifacts/" 2>/dev/null; cp -f "$err" "$artifacts/stderr.log"; rm -rf "$work" "$out" "$err"' EXIT
mkdir -p "$artifacts" "$work/frames"
rm -f "$artifacts"/*.png

cat >"$work/arkiosk.toml" <<TOML
[state]
dir = "$work/state"
[camera]
source = "emulated"
width = 1280
height = 720
[display]
backend = "headless"
frames = "$work/frames/f-%05d.png"
[appliance]
status_interval_s = 1.0
[world]
scene = "table"
TOML

events=$work/events.jsonl
"$emulate" --camera table --plug-at "$plug_s" -- "$arkiosk" --config "$work/arkiosk.toml" --events "$events" run >"$out" 2>"$err" &
pid=$!
# The frame on which the tracker was first there, from the events.
connected=""
for _ in $(seq 1 1200); do
  [ -e "$events" ] && connected=$(event_value "$events" "[x['frame'] for x in of('device_connected', device='tracker')][:1]")
  [ -n "$connected" ] && break
  kill -0 "$pid" 2>/dev/null || break
  sleep 0.1
done
if [ -z "$connected" ]; then
  echo "FAIL: the appliance never picked the tracker up"; tail -20 "$err"; kill -TERM "$pid" 2>/dev/null; wait "$pid"
  exit 1
fi
echo "ok: the tracker was picked up on frame $connected"
if [ "$connected" -lt 1 ]; then
  echo "FAIL: it was there from the first frame: the appliance took longer than $plug_s s to come up"
  kill -TERM "$pid"; wait "$pid"; exit 1
fi
# Ten frames with the tracker there, then the stop.
after=$((connected + 10))
for _ in $(seq 1 600); do
  [ -e "$work/frames/$(printf 'f-%05d.png' "$after")" ] && break
  sleep 0.1
done
# And a status that says the camera's pose now comes from the tracker.
tracked="len(of('status', camera_pose='tracked')) > 0"
for _ in $(seq 1 300); do
  python3 "$events_py" "$events" true "$tracked" && break
  sleep 0.1
done
t0=$(date +%s.%N)
t0_ns=$(python3 -c 'import time; print(time.monotonic_ns())')
kill -TERM "$pid"
wait "$pid"
rc=$?
t1=$(date +%s.%N)
cat "$out"
exit_ns=$(event_value "$events" "[x['t_ns'] for x in of('exit')][-1:]")
stop_s=$(python3 -c "print(f'{(${exit_ns:-0} - $t0_ns) * 1e-9:.3f}')")
echo "SIGTERM to the appliance's exit: $stop_s s (bound $bound_s s); to the emulator's: $(python3 -c "print(f'{$t1 - $t0:.3f}')") s"
[ "$rc" -eq 0 ] && echo "ok: it exited 0 on SIGTERM" || { echo "FAIL: exit $rc on SIGTERM"; tail -20 "$err"; failures=$((failures + 1)); }
[ -n "$exit_ns" ] && python3 -c "import sys; sys.exit(0 if 0 < $stop_s < $bound_s else 1)" && echo "ok: within $bound_s s" \
  || { echo "FAIL: it took $stop_s s to stop (or gave no exit event)"; failures=$((failures + 1)); }
json_true "$out" "j['ended'] == 'signal' and j['tracker_connects'] >= 1 and j['camera_frames'] > 0" \
  "its summary: stopped by the signal, with the tracker connected and camera frames shown"
event_true "$events" "[x['source'].startswith('shm ') and x['frame'] == 0 for x in of('device_connected', device='camera')] == [True]" \
  "the emulated camera came up at the start, once"
event_true "$events" "len(of('status')) >= 2 and all(1.0 <= x['interval_s'] < 3.0 for x in of('status'))" \
  "it gave its status at a steady interval (1 s)"
event_true "$events" "$tracked and all(x['camera_pose'] == 'scene' for x in of('frame_presented') if x['frame'] < $connected)" \
  "once the tracker is there, the camera's pose comes from its camera receiver (and not before)"
event_true "$events" "band_mismatches('tracker', 'Tracker') == [] and not any(b.startswith('Tracker') for f in of('frame_presented') if f['frame'] >= $connected for b in f['banner'])" \
  "on every frame before the plug the red band says, whole, why the tracker is missing, and on none after"
event_true "$events" "'Tracker missing: no tracker (USB 1209:000a) is attached. Retrying.' in of('frame_presented', frame=$connected - 1)[0]['banner']" \
  "on the frame before the plug: 'Tracker missing: no tracker (USB 1209:000a) is attached. Retrying.'"
event_true "$events" "of('exit')[-1]['code'] == 0 and of('stopped')[0]['summary']['ended'] == 'signal'" \
  "the stream ends with the stop and exit 0"

# The screen before and after the plug, read back by OCR.
before=$((connected - 1))
read_frame() {  # FRAME NAME: keeps the frame as an artifact and prints what OCR reads on it
  local png=$work/frames/$(printf 'f-%05d.png' "$1")
  cp "$png" "$artifacts/$2.png"
  OMP_THREAD_LIMIT=1 tesseract "$png" stdout -l eng --psm 3 2>/dev/null | tr '\n' ' '
}
text_before=$(read_frame "$before" "tracker-missing")
text_after=$(read_frame "$after" "tracker-present")
echo "frame $before reads: $text_before"
echo "frame $after reads: $text_after"
case "$text_before" in
  *"Tracker missing"*) echo "ok: before the plug the screen says the tracker is missing" ;;
  *) echo "FAIL: frame $before does not say 'Tracker missing'"; failures=$((failures + 1)) ;;
esac
case "$text_after" in
  *"Tracker missing"*) echo "FAIL: frame $after still says 'Tracker missing'"; failures=$((failures + 1)) ;;
  *"missing"*) echo "ok: after the plug the tracker is no longer named (the buttons still are: no GPIO chip here)" ;;
  *) echo "FAIL: frame $after names nothing missing, but there are no buttons here"; failures=$((failures + 1)) ;;
esac
finish
