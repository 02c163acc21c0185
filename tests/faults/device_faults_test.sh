#!/usr/bin/env bash
# Faults of the devices, end to end (issue 11): the real `arkiosk run` under
# arkiosk-emulate (the table scene; the real hidapi and libudev under umockdev).
#   A. the tracker unplugged and plugged back CYCLES times, one cycle every CYCLE_S;
#   B. 1 % of the tracker's reports corrupted, and two camera stalls of 2 s.
# What the user sees is checked on the screen (frames read back by OCR: "Tracker missing"
# while it is out, "Camera stalled" while no frame comes, and neither once they are
# back) and in the log (one line per loss and per return), and the run's summary must
# count every fault: each unplug, each corrupted report rejected, each stall.
# The frames read are those the appliance drew while it knew of the fault, by the frame
# numbers its log gives (keep_frames.py), so a busy machine cannot move them outside it.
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

# Runs the appliance under arkiosk-emulate with FAULT_OPTIONS until the log holds DONE,
# then SIGTERM. Beside it keep_frames.py keeps, for every fault and every return the log
# names with its frame, a frame drawn while it lasted (keep/EVENT-N.png), and deletes old
# frames, so a long run does not fill the disk.
# usage: run_with_faults NAME DONE_TEXT SETTLE_S TIMEOUT_S FAULT_OPTIONS...   (stops SETTLE_S after DONE_TEXT)
run_with_faults() {
  local name=$1 done_text=$2 settle_s=$3 timeout_s=$4
  shift 4
  rm -rf "$work/frames" "$work/keep" "$work/stop"
  mkdir -p "$work/frames" "$work/keep"
  : >"$err"
  "$emulate" --camera table "$@" -- "$arkiosk" --config "$work/arkiosk.toml" run >"$out" 2>"$err" &
  local pid=$!
  python3 "$(dirname "$0")/keep_frames.py" "$err" "$work/frames" "$work/keep" "$work/stop" &
  local keeper=$! deadline=$(($(date +%s) + timeout_s)) settled=""
  while kill -0 "$pid" 2>/dev/null && [ "$(date +%s)" -lt "$deadline" ]; do
    sleep 0.2
    if [ -z "$settled" ] && grep -qF -- "$done_text" "$err"; then settled=$(($(date +%s) + settle_s)); fi
    [ -n "$settled" ] && [ "$(date +%s)" -ge "$settled" ] && break
  done
  kill -TERM "$pid" 2>/dev/null
  wait "$pid"
  local rc=$?
  touch "$work/stop"
  wait "$keeper"
  cp "$err" "$artifacts/$name.log"
  cp "$out" "$artifacts/$name.json"
  [ "$rc" -eq 0 ] && echo "ok: $name: the appliance ran through it and stopped cleanly (exit 0)" \
    || { echo "FAIL: $name: exit $rc"; tail -20 "$err"; failures=$((failures + 1)); }
  [ -n "$settled" ] || { echo "FAIL: $name: never saw '$done_text' within $timeout_s s"; failures=$((failures + 1)); }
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
run_with_faults unplug "unplug/replug cycles done" 2 $((cycles * 3 + 60)) --plug-cycles "$cycles" --cycle-s "$cycle_s"
lost=$(grep -c "tracker: lost" "$err")
connected=$(grep -c "tracker: connected" "$err")
echo "the log said 'tracker: lost' $lost times and 'tracker: connected' $connected times"
[ "$lost" -eq "$cycles" ] && echo "ok: the log names each of the $cycles unplugs" || { echo "FAIL: $lost unplugs logged, not $cycles"; failures=$((failures + 1)); }
[ "$connected" -eq $((cycles + 1)) ] && echo "ok: and each return (and the first plug)" || { echo "FAIL: $connected connects logged"; failures=$((failures + 1)); }
json_true "$out" "j['tracker_connects'] == $cycles + 1 and j['tracker_disconnects'] == $cycles" "the summary counts $((cycles + 1)) connects and $cycles disconnects"
grep "tracker: lost" "$err" | head -1 | sed 's/^.*\] /  first loss: /'
screens "tracker-lost" "Tracker missing" yes "while it is out the screen says 'Tracker missing'"
screens "tracker-connected" "Tracker missing" not "once it is back the screen no longer says so"

# B. 1 % of the reports corrupted, and two camera stalls of 2 s.
run_with_faults corrupt-stall "camera stalled for 2 s, 11" 5 90 --corrupt-percent 1 \
  --camera-stall-at 4 --camera-stall-at 11 --camera-stall-s 2
sed -n 's/^arkiosk-emulate: \([0-9]*\) of \([0-9]*\) reports corrupted, \([0-9]*\) overflowed.*/\1 \2 \3/p' "$err" >"$work/counts"
read -r corrupted delivered overflowed <"$work/counts" || { corrupted=0 delivered=1 overflowed=0; }
echo "the emulator corrupted $corrupted of $delivered reports ($overflowed lost to its full queue)"
json_true "$out" "abs($corrupted / $delivered - 0.01) < 0.002" "about 1 % of the reports were corrupted"
json_true "$out" "$corrupted - $overflowed <= j['tracker_rejected'] <= $corrupted" \
  "every corrupted report that reached the appliance was rejected, and only those"
json_true "$out" "j['tracker_disconnects'] == 0 and j['tracker_reports'] > 0.9 * $delivered" \
  "the tracker stayed connected and its good reports were used"
grep "status: render" "$err" | tail -1 | sed 's/^.*\] /  last status: /'
stalls=$(grep -c "camera stalled: no frame for" "$err")
[ "$stalls" -eq 2 ] && echo "ok: the log says the camera stalled, twice" || { echo "FAIL: $stalls stalls logged, not 2"; failures=$((failures + 1)); }
grep "camera: frames again" "$err" | sed 's/^.*\] /  /'
python3 - "$err" <<'PY' && echo "ok: and that frames came again after each, 2 s later" || { echo "FAIL: the returns are not 2 s after the stalls"; failures=$((failures + 1)); }
import re, sys
gaps = [float(g) for g in re.findall(r"camera: frames again after ([0-9.]+) s", open(sys.argv[1]).read())]
sys.exit(0 if len(gaps) == 2 and all(1.8 <= g <= 3.0 for g in gaps) else 1)
PY
if grep -q "camera lost" "$err"; then echo "FAIL: a 2 s stall lost the camera"; failures=$((failures + 1)); else echo "ok: a 2 s stall does not lose the camera (no reopen)"; fi
json_true "$out" "j['camera_stalls'] == 2" "the summary counts 2 stalls"
screens "camera-stalled" "Camera stalled" yes "during a stall the screen says 'Camera stalled'"
screens "camera-frames-again" "Camera stalled" not "once frames come again it no longer does"
finish
