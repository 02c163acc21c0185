#!/usr/bin/env bash
# Faults of the devices, end to end (issue 11): the real `arkiosk run` under
# arkiosk-emulate (the table scene; the real hidapi and libudev under umockdev).
#   A. the tracker unplugged and plugged back CYCLES times, one cycle every CYCLE_S;
#   B. 1 % of the tracker's reports corrupted, and two camera stalls of 2 s.
# What the user sees is checked on the screen (frames read back by OCR: "Tracker missing"
# while it is out, "Camera stalled" while no frame comes, and neither once they are
# back). What the appliance knew is read from its event stream (--events; one event per
# loss and per return), set beside the emulator's own stream of the faults it made, and
# the run's summary must count every fault: each unplug, each corrupted report rejected,
# each stall. The frames read are those the appliance drew while it knew of the fault, by
# the frame numbers its events give (keep_frames.py), so a busy machine cannot move them
# outside it.
# usage: device_faults_test.sh ARKIOSK ARKIOSK_EMULATE ARTIFACTS_DIR CYCLES CYCLE_S
set -u
arkiosk=$1
emulate=$2
artifacts=$3
cycles=$4
cycle_s=$5
source "$(dirname "$0")/../lib/cli_assert.sh"
source "$(dirname "$0")/../lib/run_config.sh"
work=$(mktemp -d)
trap '[ -n "${KEEP_WORK:-}" ] || rm -rf "$work"; rm -f "$out" "$err"' EXIT
rm -rf "$artifacts"
mkdir -p "$artifacts"

write_headless_run_config "$work/arkiosk.toml" "$work/state" "$work/frames"

# Runs the appliance under arkiosk-emulate with FAULT_OPTIONS, which start once the
# appliance has drawn a frame with its tracker there (SIGUSR1: --faults-on-usr1; a fault
# while it still sets up would be one it has no screen for), until the emulator's events
# ($emulated) make DONE_EXPR true, then SIGTERM; the appliance's events are in $events.
# Beside it keep_frames.py keeps, for every fault and every return the events name with
# its frame, a frame drawn while it lasted (keep/EVENT-N.png), and deletes old frames, so
# a long run does not fill the disk.
# usage: run_with_faults NAME DONE_EXPR SETTLE_S TIMEOUT_S FAULT_OPTIONS...   (stops SETTLE_S after DONE_EXPR)
events=$work/run.jsonl emulated=$work/emulate.jsonl
run_with_faults() {
  local name=$1 done_expr=$2 settle_s=$3 timeout_s=$4
  shift 4
  rm -rf "$work/frames" "$work/keep" "$work/stop" "$events" "$emulated"
  mkdir -p "$work/frames" "$work/keep"
  : >"$err"
  "$emulate" --events "$emulated" --faults-on-usr1 --camera table "$@" -- \
    "$arkiosk" --config "$work/arkiosk.toml" --events "$events" run >"$out" 2>"$err" &
  local pid=$!
  python3 "$(dirname "$0")/keep_frames.py" "$events" "$work/frames" "$work/keep" "$work/stop" &
  local keeper=$! deadline=$(($(date +%s) + timeout_s)) settled="" begun=""
  local up="any(x['frame'] > c['frame'] for c in of('device_connected', device='tracker') for x in of('frame_presented'))"
  while kill -0 "$pid" 2>/dev/null && [ "$(date +%s)" -lt "$deadline" ]; do
    sleep 0.2
    if [ -z "$begun" ] && [ -e "$events" ] && python3 "$events_py" "$events" true "$up"; then
      kill -USR1 "$pid" && begun=1
    fi
    if [ -z "$settled" ] && [ -e "$emulated" ] && python3 "$events_py" "$emulated" true "$done_expr"; then
      settled=$(($(date +%s) + settle_s))
    fi
    [ -n "$settled" ] && [ "$(date +%s)" -ge "$settled" ] && break
  done
  kill -TERM "$pid" 2>/dev/null
  wait "$pid"
  local rc=$?
  touch "$work/stop"
  wait "$keeper"
  cp "$err" "$artifacts/$name.log"
  cp "$out" "$artifacts/$name.json"
  cp "$events" "$artifacts/$name-events.jsonl"
  cp "$emulated" "$artifacts/$name-emulated.jsonl"
  [ "$rc" -eq 0 ] && echo "ok: $name: the appliance ran through it and stopped cleanly (exit 0)" \
    || { echo "FAIL: $name: exit $rc"; tail -20 "$err"; failures=$((failures + 1)); }
  [ -n "$settled" ] || { echo "FAIL: $name: the emulator's events never made '$done_expr' true within $timeout_s s"; failures=$((failures + 1)); }
}

ocr() {  # PNG: what tesseract reads on it, on one line
  OMP_THREAD_LIMIT=1 tesseract "$1" stdout -l eng --psm 3 2>/dev/null | tr '\n' ' '
}
# SCREENS says TEXT (or, with "not", does not) on every kept frame of EVENT; K of them at most are read.
screens() {  # EVENT TEXT yes|not DESCRIPTION
  local event=$1 text=$2 want=$3 what=$4 read=0 bad=0 shown=""
  for png in $(ls "$work"/keep/"$event"-*.png 2>/dev/null | awk 'NR % 10 == 1'); do
    local t
    t=$(ocr "$png")
    read=$((read + 1))
    local wrong=""
    if [[ $t == *"$text"* ]]; then [ "$want" = not ] && wrong=1; else [ "$want" = yes ] && wrong=1; fi
    if [ -n "$wrong" ]; then
      bad=$((bad + 1))
      cp "$png" "$artifacts/wrong-$(basename "$png")"
      echo "  wrong: $(basename "$png") reads: $t"
    fi
    [ -z "$shown" ] && { shown=$t; cp "$png" "$artifacts/$event.png"; }
  done
  echo "  e.g. $event frame reads: $shown"
  if [ "$read" -gt 0 ] && [ "$bad" -eq 0 ]; then echo "ok: $what ($read frames read)"; else
    echo "FAIL: $what: $bad of $read frames wrong"; failures=$((failures + 1)); fi
}

# A. Unplug and replug.
run_with_faults unplug "of('tracker_plugged', why='--plug-cycles', cycle=$cycles)" 2 $((cycles * 3 + 60)) \
  --plug-cycles "$cycles" --cycle-s "$cycle_s"
event_true "$emulated" "len(of('tracker_unplugged')) == $cycles and len(of('tracker_plugged')) == $cycles" \
  "the emulator unplugged and replugged the tracker $cycles times"
echo "the appliance's events: $(event_value "$events" "len(of('device_lost', device='tracker'))") losses and" \
  "$(event_value "$events" "len(of('device_connected', device='tracker'))") connections of the tracker"
event_true "$events" "[x['disconnects'] for x in of('device_lost', device='tracker')] == list(range(1, $cycles + 1))" \
  "the appliance noticed each of the $cycles unplugs, once, counting them 1 to $cycles"
event_true "$events" "[x['connects'] for x in of('device_connected', device='tracker')] == list(range(1, $cycles + 2))" \
  "and each return (and the first plug), counting them 1 to $((cycles + 1))"
event_true "$events" "all(a['t_ns'] < b['t_ns'] < c['t_ns'] for a, b, c in zip(of('device_connected', device='tracker'), of('device_lost', device='tracker'), of('device_connected', device='tracker')[1:]))" \
  "losses and returns alternate"
# The red band's line, whole, on every frame: why the tracker went, then why it is not
# back, each as the events gave it; nothing once it is back (OCR reads a sample below).
echo "  frames whose band is wrong: $(event_value "$events" "str(band_mismatches('tracker', 'Tracker')[:3])")"
event_true "$events" "band_mismatches('tracker', 'Tracker') == []" \
  "every frame drawn while it was out says why in the red band, whole, and no frame while it was there does"
event_true "$events" "{b for f in of('frame_presented') for b in f['banner'] if b.startswith('Tracker')} >= {'Tracker missing: tracker AKT-EMU-00000001 at /dev/hidraw0 stopped answering: No such device. Retrying.', 'Tracker missing: no tracker (USB 1209:000a) is attached. Retrying.'}" \
  "among them 'Tracker missing: tracker AKT-EMU-00000001 at /dev/hidraw0 stopped answering: No such device. Retrying.' and 'Tracker missing: no tracker (USB 1209:000a) is attached. Retrying.'"
json_true "$out" "j['tracker_connects'] == $cycles + 1 and j['tracker_disconnects'] == $cycles" "the summary counts $((cycles + 1)) connects and $cycles disconnects"
echo "  first loss: $(event_value "$events" "of('device_lost', device='tracker')[0]")"
screens "tracker-lost" "Tracker missing" yes "while it is out the screen says 'Tracker missing'"
screens "tracker-connected" "Tracker missing" not "once it is back the screen no longer says so"

# B. 1 % of the reports corrupted, and two camera stalls of 2 s.
run_with_faults corrupt-stall "of('camera_stalled', stall=2)" 5 90 --corrupt-percent 1 \
  --camera-stall-at 4 --camera-stall-at 11 --camera-stall-s 2
read -r corrupted delivered overflowed < <(event_value "$emulated" \
  "' '.join(str(of('stopped')[0][k]) for k in ('reports_corrupted', 'reports_delivered', 'reports_overflowed'))") \
  || { corrupted=0 delivered=1 overflowed=0; }
echo "the emulator corrupted $corrupted of $delivered reports ($overflowed lost to its full queue)"
json_true "$out" "abs($corrupted / $delivered - 0.01) < 0.002" "about 1 % of the reports were corrupted"
json_true "$out" "$corrupted - $overflowed <= j['tracker_rejected'] <= $corrupted" \
  "every corrupted report that reached the appliance was rejected, and only those"
json_true "$out" "j['tracker_disconnects'] == 0 and j['tracker_reports'] > 0.9 * $delivered" \
  "the tracker stayed connected and its good reports were used"
echo "  last status: $(event_value "$events" "of('status')[-1]")"
event_true "$events" "[x['stalls'] for x in of('camera_stalled')] == [1, 2]" "the appliance noticed the camera stall, twice"
echo "  frames again after: $(event_value "$events" "str([round(x['after_s'], 2) for x in of('camera_frames_again')])") s"
event_true "$events" "len(of('camera_frames_again')) == 2 and all(1.8 <= x['after_s'] <= 3.0 for x in of('camera_frames_again'))" \
  "and that frames came again after each, 2 s later"
event_true "$events" "of('device_lost', device='camera') == [] and len(of('device_connected', device='camera')) == 1" \
  "a 2 s stall does not lose the camera (no reopen)"
json_true "$out" "j['camera_stalls'] == 2" "the summary counts 2 stalls"
event_true "$events" "all(any(re.fullmatch(r'Camera stalled: no frame for [0-9]+[.][0-9] s', b) for b in f['banner']) for f in of('frame_presented') if any(s['frame'] <= f['frame'] < a['frame'] for s, a in zip(of('camera_stalled'), of('camera_frames_again')))) and not any(b.startswith('Camera') for f in of('frame_presented') for b in f['banner'] if not any(s['frame'] <= f['frame'] < a['frame'] for s, a in zip(of('camera_stalled'), of('camera_frames_again'))))" \
  "every frame drawn during a stall, and only those, says 'Camera stalled: no frame for N.N s', whole"
screens "camera-stalled" "Camera stalled" yes "during a stall the screen says 'Camera stalled'"
screens "camera-frames-again" "Camera stalled" not "once frames come again it no longer does"
finish
