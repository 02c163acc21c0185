#!/usr/bin/env bash
# The real arkiosk process against the emulated tracker served by arkiosk-emulate:
# list, info (and a refused protocol version), stream, and unplug/replug mid-stream.
# usage: tracker_cli_test.sh ARKIOSK ARKIOSK_EMULATE TRAJECTORY_DIR
set -u
arkiosk=$1
emulate=$2
trajectories=$3
source "$(dirname "$0")/../lib/cli_assert.sh"

run 0 "list with no tracker attached" -- "$arkiosk" tracker list
contains "$out" "[]" "an empty JSON list"
contains "$err" "no tracker (USB 1209:000a) is attached" "and says so"
run 1 "info with no tracker attached fails" -- "$arkiosk" tracker info
contains "$err" "no tracker" "naming what is missing"

run 0 "list finds the emulated tracker" -- "$emulate" --serial AKT-CLI-0000001 -- "$arkiosk" tracker list
contains "$out" '"serial": "AKT-CLI-0000001"' "with its serial"
run 0 "info does the handshake" -- "$emulate" -- "$arkiosk" tracker info
contains "$out" '"protocol_version": 1' "and prints the protocol version"
run 1 "a tracker with another protocol version is refused" -- "$emulate" --protocol-version 3 -- "$arkiosk" tracker info
contains "$err" "speaks protocol version 3; this arkiosk speaks version 1" "naming both versions"

run 0 "stream --json for 1 s" -- "$emulate" -- "$arkiosk" tracker stream --seconds 1 --json
# How many reports fit in 1 s of wall time depends on the machine's load (the handshake
# comes out of that second; bench/tracker_pipeline_bench measures the rate), so check what
# does not: every report is printed, and with the kernel's 64-report queue every report
# the device sent between the first and the last read is either printed or counted lost.
samples=$(grep -c '"type":"sample"' "$out")
grep '"type":"stats"' "$out" >"$out.stats"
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
contains "$out" '"type":"stats"' "ends with the statistics"

run 0 "stream survives an unplug and a replug" -- "$emulate" --unplug-at 0.6 --replug-at 1.2 -- "$arkiosk" tracker stream --seconds 4
json_true "$out" "j['disconnects'] == 1" "the unplug is counted"
json_true "$out" "j['connects'] == 2" "and the reconnect"
contains "$err" "stopped answering" "the unplug is reported"

run 0 "a trajectory file drives the emulated tracker" -- "$emulate" --trajectory "$trajectories/pivot-calibration.json" -- "$arkiosk" tracker stream --seconds 1
json_true "$out" "j['reports'] >= 100 and j['rejected'] == {k: 0 for k in j['rejected']}" "and streams, nothing rejected"
bad=$(mktemp --suffix=.json)
echo '{"format": "arkiosk-trajectory", "version": 1, "camera": {"type": "spin"}}' >"$bad"
run 2 "a bad trajectory file is refused" -- "$emulate" --trajectory "$bad" -- "$arkiosk" tracker list
contains "$err" "camera.type: 'spin' is not one of static, keyframes, pivot" "naming the key"
rm -f "$bad"

rec=$(mktemp --suffix=.aktrec)
run 0 "record 1 s" -- "$emulate" -- "$arkiosk" tracker record "$rec" --seconds 1
# How many are recorded in 1 s depends on the machine's load; that each is kept is the
# replay's check below.
recorded=$(grep -o '"records": [0-9]*' "$out" | grep -o '[0-9]*$')
if [ "${recorded:-0}" -ge 100 ]; then echo "ok: $recorded reports recorded"
else echo "FAIL: only ${recorded:-0} reports recorded"; failures=$((failures + 1)); fi
run 0 "the recording replays without a tracker" -- "$arkiosk" tracker stream --replay "$rec" --seconds 1.5 --json
replayed=$(grep -c '"type":"sample"' "$out")
if [ "$replayed" -eq "${recorded:-x}" ]; then echo "ok: all $replayed recorded reports replayed"; else
  echo "FAIL: $replayed of ${recorded:-?} reports replayed"; failures=$((failures + 1)); fi
printf 'AKTREC\n{"format": "arkiosk-tracker-recording", "version": 9, "device": {}}\n' >"$rec"
run 1 "a recording from a newer format is refused" -- "$arkiosk" tracker stream --replay "$rec" --seconds 1
contains "$err" "recording format version 9 is not supported" "naming the version"
rm -f "$rec"

# Live pointer calibration through the real driver: the emulated pointer pivots about
# (0.10, 0.05, 0.80) m with its tip 15 cm along the receiver's z (hil/motions.hpp).
run 0 "calibrate pointer --live records and calibrates the emulated pointer" -- "$emulate" -- \
  "$arkiosk" calibrate pointer --live 3 --json
json_true "$out" "max(abs(a - b) for a, b in zip(j['tip_in_receiver_m'], [0, 0, 0.15])) < 1e-4 and max(abs(a - b) for a, b in zip(j['pivot_in_tracker_m'], [0.10, 0.05, 0.80])) < 1e-4" \
  "the tip and pivot are the scripted ones within 0.1 mm"
contains "$err" "poses kept (tracking)" "progress each second"
run 1 "calibrate pointer --live with no tracker" -- "$arkiosk" calibrate pointer --live 1
contains "$err" "no pointer poses from the tracker" "says so"

finish
