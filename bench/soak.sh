#!/usr/bin/env bash
# Soak (issue 11): the real appliance for MINUTES (default 30) on the emulated devices,
# the tracker at 1 kHz, rendering at the display's rate, and a gravity drop from the
# menu every DROP_EVERY_S (default 60). Every SAMPLE_S (default 10) it records the
# process's resident memory, open file descriptors and threads from /proc, and at the end
# prints them at the start and the end, with the change per hour fitted over the second
# half of the run (after the caches have warmed). A bench: it prints numbers, it does not
# pass or fail. Outside CI: it takes the machine for the whole time.
# Writes samples.csv and run.log to build/soak (or $SOAK_OUT).
# usage: bench/soak.sh [MINUTES] [BUILD_DIR]   (BUILD_DIR default build/ci; MINUTES may be a
# fraction: CI smoke-runs it for 0.25)
set -euo pipefail
cd "$(dirname "$0")/.."
minutes=${1:-30}
max_s=$(awk -v m="$minutes" 'BEGIN { if (m + 0 <= 0) exit 1; printf "%g", m * 60 }') ||
  { echo "soak: MINUTES must be a positive number, not '$minutes'"; exit 2; }
build=${2:-build/ci}
drop_every_s=${DROP_EVERY_S:-60}
sample_s=${SAMPLE_S:-10}
# The sampling starts at the first status line: one every sample (10 s at most), so that
# a short run (CI's 15 s smoke run) is sampled from its start.
status_s=$(awk -v s="$sample_s" 'BEGIN { printf "%.3f", (s < 10 ? s : 10) }')  # a TOML float
arkiosk=$build/host/app/arkiosk
emulate=$build/hil/tracker/arkiosk-emulate
[ -x "$arkiosk" ] && [ -x "$emulate" ] || { echo "soak: build $build first (cmake --build --preset ci)"; exit 1; }
out=$(realpath -m "${SOAK_OUT:-build/soak}")  # SOAK_OUT: where its files go
rm -rf "$out"
mkdir -p "$out/state"
trajectory=$PWD/hil/trajectories/pivot-calibration.json

cat >"$out/arkiosk.toml" <<TOML
[state]
dir = "$out/state"
[camera]
source = "emulated"
width = 1280
height = 720
[display]
backend = "headless"
[appliance]
status_interval_s = $status_s
[world]
scene = "table"
TOML
# The menu, once a minute: OK opens it, Down three times to "Drop objects", OK drops,
# Back closes it (as the demo's table story does).
python3 - "$out/presses.json" "$minutes" "$drop_every_s" <<'PY'
import json, sys
path, minutes, every = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
presses, t = [], 5.0
while t + 3 < minutes * 60:
    for k, button in enumerate(["ok", "down", "down", "down", "ok", "back"]):
        presses.append({"button": button, "at_s": round(t + 0.5 * k, 3), "hold_ms": 80, "bounce_ms": 5})
    t += every
json.dump({"presses": presses}, open(path, "w"))
print(f"soak: {minutes:g} min, a drop every {every:g} s ({len(presses) // 6} drops)")
PY

"$emulate" --camera table --trajectory "$trajectory" -- umockdev-wrapper "$arkiosk" --config "$out/arkiosk.toml" \
  run --max-s "$max_s" --test-emulate-buttons "$out/presses.json" --test-emulate-tracker "$trajectory" \
  >"$out/summary.json" 2>"$out/run.log" &
runner=$!
# The appliance is the process that runs $arkiosk with "run" (umockdev-wrapper execs it).
pid=""
for _ in $(seq 1 300); do
  pid=$(pgrep -n -f "$arkiosk --config $out/arkiosk.toml run" || true)
  [ -n "$pid" ] && grep -q "status: render" "$out/run.log" 2>/dev/null && break
  sleep 0.2
done
[ -n "$pid" ] || { echo "soak: the appliance did not start"; tail -20 "$out/run.log"; exit 1; }
echo "t_s,rss_kib,fds,threads" >"$out/samples.csv"
t0=$(date +%s)
while kill -0 "$pid" 2>/dev/null; do
  rss=$(awk '/^VmRSS:/ {print $2}' "/proc/$pid/status" 2>/dev/null || true)
  threads=$(awk '/^Threads:/ {print $2}' "/proc/$pid/status" 2>/dev/null || true)
  fds=$(ls "/proc/$pid/fd" 2>/dev/null | wc -l)
  [ -n "$rss" ] && echo "$(($(date +%s) - t0)),$rss,$fds,$threads" >>"$out/samples.csv"
  sleep "$sample_s"
done
wait "$runner" || echo "soak: the run exited $?"

python3 - "$out/samples.csv" "$out/run.log" <<'PY'
import csv, statistics, sys
rows = [{k: int(v) for k, v in r.items()} for r in csv.DictReader(open(sys.argv[1]))]
log = open(sys.argv[2]).read()
if len(rows) < 4:
    sys.exit("soak: too few samples")
half = [r for r in rows if r["t_s"] >= rows[-1]["t_s"] / 2]
def slope(key):  # least squares, per hour
    xs, ys = [r["t_s"] / 3600 for r in half], [r[key] for r in half]
    mx, my = statistics.fmean(xs), statistics.fmean(ys)
    sxx = sum((x - mx) ** 2 for x in xs)
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx if sxx else 0.0
first, last = rows[0], rows[-1]
print(f"soak: {len(rows)} samples over {last['t_s'] / 60:.1f} min; "
      f"drops asked from the menu: {log.count('menu: drop objects')}")
print(f"{'':10} {'start':>10} {'end':>10} {'min':>10} {'max':>10} {'second half, per hour':>22}")
for key, unit in (("rss_kib", "KiB"), ("fds", ""), ("threads", "")):
    vals = [r[key] for r in rows]
    print(f"{key:10} {first[key]:>10} {last[key]:>10} {min(vals):>10} {max(vals):>10} {slope(key):>+18.1f} {unit}")
status = [l for l in log.splitlines() if "status: render" in l]
if status:
    print("last status:", status[-1].split("] ", 1)[-1])
PY
