#!/usr/bin/env bash
# The real arkiosk process against the emulated tracker served by arkiosk-emulate:
# list, info (and a refused protocol version), stream, and unplug/replug mid-stream.
# usage: tracker_cli_test.sh ARKIOSK ARKIOSK_EMULATE TRAJECTORY_DIR
set -u
arkiosk=$1
emulate=$2
trajectories=$3
source "$(dirname "$0")/../lib/cli_assert.sh"
lib=$(cd "$(dirname "$0")/../lib" && pwd)
# of_type FILE TYPE: the lines of FILE, JSON lines (stream --json), whose "type" is TYPE.
of_type() {
  python3 -c 'import json, sys
for line in open(sys.argv[1]):
    if json.loads(line).get("type") == sys.argv[2]: print(line, end="")' "$1" "$2"
}

run 0 "list with no tracker attached" -- "$arkiosk" tracker list
json_true "$out" "j == []" "an empty JSON list"
says "$err" "no tracker (USB 1209:000a) is attached" "and says so"
run 1 "info with no tracker attached fails" -- "$arkiosk" tracker info
says "$err" "no tracker (USB 1209:000a) is attached" "naming what is missing"

run 0 "list finds the emulated tracker" -- "$emulate" --serial AKT-CLI-0000001 -- "$arkiosk" tracker list
json_true "$out" "[t['serial'] for t in j] == ['AKT-CLI-0000001']" "with its serial"
run 0 "info does the handshake" -- "$emulate" -- "$arkiosk" tracker info
json_true "$out" "j['protocol_version'] == 1" "and prints the protocol version"
run 1 "a tracker with another protocol version is refused" -- "$emulate" --protocol-version 3 -- "$arkiosk" tracker info
says "$err" "tracker AKT-EMU-00000001 speaks protocol version 3; this arkiosk speaks version 1 (update the tracker firmware or arkiosk to match)" \
  "naming both versions"

run 0 "stream --json for 1 s" -- "$emulate" -- "$arkiosk" tracker stream --seconds 1 --json
# How many reports fit in 1 s of wall time depends on the machine's load (the handshake
# comes out of that second; bench/tracker_pipeline_bench measures the rate), so check what
# does not: every report is printed, and with the kernel's 64-report queue every report
# the device sent between the first and the last read is either printed or counted lost.
samples=$(of_type "$out" sample | wc -l)
of_type "$out" stats >"$out.stats"
json_true "$out.stats" "j['reports'] == $samples and j['reports'] >= 100" "one JSON line per report ($samples)"
python3 - "$out" <<'PY' && echo "ok: the printed reports and the lost count cover every sequence number" \
  || { echo "FAIL: reports went missing without being counted lost"; failures=$((failures + 1)); }
import json, sys
lines = [json.loads(l) for l in open(sys.argv[1]) if l.startswith("{")]
seqs = [l["sequence"] for l in lines if l.get("type") == "sample"]
stats = next(l for l in lines if l.get("type") == "stats")
span = 1 + sum((b - a) % 65536 for a, b in zip(seqs, seqs[1:]))
sys.exit(0 if len(seqs) + stats["lost"] == span else 1)
PY
rm -f "$out.stats"
json_true <(tail -n 1 "$out") "j['type'] == 'stats'" "ends with the statistics"

run 0 "stream survives an unplug and a replug" -- "$emulate" --unplug-at 0.6 --replug-at 1.2 -- "$arkiosk" tracker stream --seconds 4
json_true "$out" "j['disconnects'] == 1" "the unplug is counted"
json_true "$out" "j['connects'] == 2" "and the reconnect"
says "$err" "tracker AKT-EMU-00000001 at /dev/hidraw0 stopped answering: No such device; reconnecting" "the unplug is reported"

run 0 "a trajectory file drives the emulated tracker" -- "$emulate" --trajectory "$trajectories/pivot-calibration.json" -- "$arkiosk" tracker stream --seconds 1
json_true "$out" "j['reports'] >= 100 and j['rejected'] == {k: 0 for k in j['rejected']}" "and streams, nothing rejected"
bad=$(mktemp --suffix=.json)
echo '{"format": "arkiosk-trajectory", "version": 1, "camera": {"type": "spin"}}' >"$bad"
run 2 "a bad trajectory file is refused" -- "$emulate" --trajectory "$bad" -- "$arkiosk" tracker list
says "$err" "arkiosk-emulate: $bad: camera.type: 'spin' is not one of static, keyframes, pivot" "naming the key"
rm -f "$bad"

rec=$(mktemp --suffix=.aktrec)
run 0 "record 1 s" -- "$emulate" -- "$arkiosk" tracker record "$rec" --seconds 1
# How many are recorded in 1 s depends on the machine's load; that each is kept is the
# replay's check below.
recorded=$(python3 -c "import json, sys; print(json.load(open(sys.argv[1]))['recorded']['records'])" "$out")
if [ "${recorded:-0}" -ge 100 ]; then echo "ok: $recorded reports recorded"
else echo "FAIL: only ${recorded:-0} reports recorded"; failures=$((failures + 1)); fi
run 0 "the recording replays without a tracker" -- "$arkiosk" tracker stream --replay "$rec" --seconds 1.5 --json
replayed=$(of_type "$out" sample | wc -l)
if [ "$replayed" -eq "${recorded:-x}" ]; then echo "ok: all $replayed recorded reports replayed"; else
  echo "FAIL: $replayed of ${recorded:-?} reports replayed"; failures=$((failures + 1)); fi
printf 'AKTREC\n{"format": "arkiosk-tracker-recording", "version": 9, "device": {}}\n' >"$rec"
run 1 "a recording from a newer format is refused" -- "$arkiosk" tracker stream --replay "$rec" --seconds 1
says "$err" "$rec: recording format version 9 is not supported (this build reads version 1)" "naming the version"
rm -f "$rec"

# Live pointer calibration through the real driver: the emulated pointer pivots about
# (0.10, 0.05, 0.80) m with its tip 15 cm along the receiver's z (hil/motions.hpp).
run 0 "calibrate pointer --live records and calibrates the emulated pointer" -- "$emulate" -- \
  "$arkiosk" calibrate pointer --live 3 --json
json_true "$out" "max(abs(a - b) for a, b in zip(j['tip_in_receiver_m'], [0, 0, 0.15])) < 1e-4 and max(abs(a - b) for a, b in zip(j['pivot_in_tracker_m'], [0.10, 0.05, 0.80])) < 1e-4" \
  "the tip and pivot are the scripted ones within 0.1 mm"
# How many poses are kept by each second depends on the machine's pace: each second's
# line is matched whole but for its count, and the counts must grow to at most the total.
python3 - "$lib" "$err" "$out" <<'PY' && echo "ok: progress each second" || { echo "FAIL: progress each second"; failures=$((failures + 1)); }
import json, re, sys
sys.path.insert(0, sys.argv[1])
from says import message
lines = [message(line) for line in open(sys.argv[2]).read().split("\n") if line]
progress = [re.fullmatch(r"\[(\d+)/3 s\] (\d+) poses kept \(tracking\)", line) for line in lines]
progress = [(int(m[1]), int(m[2])) for m in progress if m]
counts = [n for _, n in progress]
total = json.load(open(sys.argv[3]))["total"]
ok = [second for second, _ in progress] == [1, 2, 3] and 0 < counts[0] <= counts[1] <= counts[2] <= total
if not ok:
    print(f"  the progress lines (second, poses kept): {progress}; {total} poses in all")
sys.exit(0 if ok else 1)
PY
run 1 "calibrate pointer --live with no tracker" -- "$arkiosk" calibrate pointer --live 1
says "$err" "no pointer poses from the tracker: no tracker (USB 1209:000a) is attached" "says so"

finish
