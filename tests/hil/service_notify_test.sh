#!/usr/bin/env bash
# `arkiosk run` as systemd runs it (Type=notify, WatchdogSec): a datagram socket of our
# own stands in for systemd's NOTIFY_SOCKET and WATCHDOG_USEC asks for a 2 s watchdog.
# The appliance must say READY=1 once it is up, then WATCHDOG=1 well within every 2 s
# while both its loops run. Then its real-time loop is made to hang
# (--test-stall-realtime-at): the watchdog must be starved from then on, which is what
# makes systemd restart it, and the log and STATUS= must say why. STOPPING=1 at the end.
# usage: service_notify_test.sh ARKIOSK ARKIOSK_EMULATE ARTIFACTS_DIR STALL_AT_S
set -u
arkiosk=$1
emulate=$2
artifacts=$3
stall_s=$4
source "$(dirname "$0")/../lib/cli_assert.sh"
work=$(mktemp -d)
trap 'rm -rf "$work" "$out" "$err"' EXIT
rm -rf "$artifacts"
mkdir -p "$artifacts" "$work/state"
# The emulated pointer's calibration (tip 0.15 m along its receiver's z), so the real-time
# loop runs: without it there is no loop to watch.
cat >"$work/state/pointer.json" <<'JSON'
{"arkiosk_state": 1, "schema": 1, "kind": "pointer_calibration", "saved_unix_ns": 1797842065591902663,
 "data": {"inliers": 60, "total": 60, "rms_m": 0.0003, "pivot_in_tracker_m": [0.1, 0.05, 0.8],
          "tip_in_receiver_m": [0.0, 0.0, 0.15]}}
JSON
cat >"$work/arkiosk.toml" <<TOML
[state]
dir = "$work/state"
[camera]
source = "emulated"
width = 1280
height = 720
[display]
backend = "headless"
[appliance]
status_interval_s = 1.0
[world]
scene = "wall"
TOML

# The stand-in for systemd: every datagram, with its arrival time, one per line as JSON.
cat >"$work/systemd.py" <<'PY'
import json, socket, sys, time
s = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
s.bind(sys.argv[1])
s.settimeout(0.2)
with open(sys.argv[2], "w", buffering=1) as out:
    print("listening", flush=True)
    while True:
        try:
            message = s.recv(4096).decode()
        except socket.timeout:
            continue
        out.write(json.dumps({"t": time.monotonic(), "message": message}) + "\n")
PY
python3 "$work/systemd.py" "$work/notify" "$artifacts/notifications.jsonl" >"$work/listening" &
listener=$!
trap 'kill "$listener" 2>/dev/null; rm -rf "$work" "$out" "$err"' EXIT
for _ in $(seq 1 50); do grep -q listening "$work/listening" && break; sleep 0.1; done
max_s=$(python3 -c "print($stall_s + 6)")
run 0 "the appliance runs with a notify socket and a 2 s watchdog, its real-time loop hung at $stall_s s" -- \
  env NOTIFY_SOCKET="$work/notify" WATCHDOG_USEC=2000000 \
  "$emulate" --camera wall -- "$arkiosk" --config "$work/arkiosk.toml" --events "$artifacts/events.jsonl" run --max-s "$max_s" \
  --test-stall-realtime-at "$stall_s"
sleep 0.3
kill "$listener"; wait "$listener" 2>/dev/null
cp "$err" "$artifacts/run.log"
events=$artifacts/events.jsonl
event_true "$events" "len(of('manipulation_on')) == 1" "the real-time loop started (the pointer's calibration is in the state)"
event_true "$events" "[x['feed_every_s'] for x in of('watchdog_on')] == [1.0]" "it took the watchdog interval from WATCHDOG_USEC: fed every 1.0 s"
event_true "$events" "len(of('watchdog_withheld')) >= 1 and all(x['t_ns'] > of('started')[0]['t_ns'] + $stall_s * 1e9 for x in of('watchdog_withheld'))" \
  "the watchdog was starved only once the loop hung at $stall_s s"
event_true "$events" "all(any(x['module'] == 'run' and 0 <= w['t_ns'] - x['t_ns'] < 1e9 for x in of('error')) for w in of('watchdog_withheld'))" \
  "and that was reported as an error"
python3 - "$artifacts/notifications.jsonl" >"$artifacts/check.json" <<'PY'
import json, sys
got = [json.loads(line) for line in open(sys.argv[1])]
kinds = [g["message"] for g in got]
ready = [i for i, m in enumerate(kinds) if m.startswith("READY=1")]
stalled = [i for i, m in enumerate(kinds) if "real-time loop has stopped ticking" in m]
cut = stalled[0] if stalled else len(got)
before = [g["t"] for g in got[:cut] if g["message"] == "WATCHDOG=1"]
after = [g["t"] for g in got[cut:] if g["message"] == "WATCHDOG=1"]
gaps = [b - a for a, b in zip(before, before[1:])]
print(json.dumps({
    "first_is_ready": bool(ready) and ready[0] == 0,
    "feeds_before_stall": len(before), "worst_gap_s": max(gaps) if gaps else None,
    "stall_reported": bool(stalled), "feeds_after_stall": len(after),
    "starved_s": (got[-1]["t"] - before[-1]) if before else None,
    "last_is_stopping": bool(kinds) and kinds[-1] == "STOPPING=1"}))
PY
cat "$artifacts/check.json"
json_true "$artifacts/check.json" "j['first_is_ready']" "READY=1 came first, once the appliance was up"
json_true "$artifacts/check.json" "j['feeds_before_stall'] >= 2 and j['worst_gap_s'] < 2.0" \
  "WATCHDOG=1 came within every 2 s interval while both loops ran"
json_true "$artifacts/check.json" "j['stall_reported'] and j['feeds_after_stall'] == 0" \
  "once the real-time loop hung, STATUS= said so and no WATCHDOG=1 came again"
json_true "$artifacts/check.json" "j['starved_s'] > 4.0" \
  "the watchdog went unfed for more than twice its 2 s interval: systemd would have restarted it"
json_true "$artifacts/check.json" "j['last_is_stopping']" "STOPPING=1 came last"
finish
