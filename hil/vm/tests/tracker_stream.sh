#!/bin/bash
# In the VM: 10 s of the tracker at 1 kHz through the kernel (vhci_hcd, usbhid, hidraw)
# into arkiosk's driver. Loss is counted by sequence number: every report the firmware
# sent must arrive. The latency from a report's sample to the driver's pose history is
# printed, against the device clock's true origin (arkiosk-usbip's clock_origin_ns: the
# firmware's clock runs on the guest's CLOCK_MONOTONIC), with the driver's own figures.
# usage: tracker_stream.sh ARKIOSK ARKIOSK_USBIP SECONDS
arkiosk=$1 USBIP=$2 seconds=${3:-10}
source "$(dirname "$0")/lib.sh"
load_modules vhci_hcd usbhid hid_generic
start_usbip /tmp/usbip.jsonl tracker --serial AKT-VM-STREAM-01
wait_for 20 have_tracker_hidraw || { fail "no hidraw node within 20 s"; finish; }
origin=$(jq -r 'select(.event == "attached") | .clock_origin_ns' /tmp/usbip.jsonl)

"$arkiosk" tracker stream --seconds "$seconds" --rate 1000 --json >/tmp/stream.jsonl 2>/tmp/stream.err ||
  { fail "arkiosk tracker stream failed"; cat /tmp/stream.err; }
stop_usbip || fail "arkiosk-usbip did not stop cleanly"
stats=$(tail -n 1 /tmp/stream.jsonl)
echo "driver: $(jq -c '{reports, lost, rate_hz, rejected, latency_ms, connects, disconnects}' <<<"$stats")"
echo "firmware: $(jq -c 'select(.event == "stopped")' /tmp/usbip.jsonl)"

reports=$(jq .reports <<<"$stats")
check "streamed from the tracker" [ "$(jq -r .status <<<"$stats")" = "streaming from AKT-VM-STREAM-01" ]
check "lost by sequence number: $(jq .lost <<<"$stats") of $reports" [ "$(jq .lost <<<"$stats")" = 0 ]
check "no malformed report" [ "$(jq '[.rejected[]] | add' <<<"$stats")" = 0 ]
check "one connection, no disconnect" [ "$(jq -r '"\(.connects) \(.disconnects)"' <<<"$stats")" = "1 0" ]
# The report rate through the kernel: the firmware's 1 kHz within 2 %.
check "rate $(jq .rate_hz <<<"$stats") Hz is 1000 Hz within 2 %" jq -e '.rate_hz > 980 and .rate_hz < 1020' <<<"$stats"
check "$reports reports in $seconds s" [ "$reports" -ge $((seconds * 950)) ]

# The true latency of each report: read time minus the sample's time on the same clock.
jq -r --argjson origin "$origin" 'select(.type == "sample") | (.read_ns - $origin - .device_time_us * 1000) / 1e6' \
  /tmp/stream.jsonl | sort -g >/tmp/latency.txt
n=$(wc -l </tmp/latency.txt)
quantile() { sed -n "$(((n * $1 + 99) / 100))p" /tmp/latency.txt; }
echo "report -> pose history latency (ms), $n reports: p50 $(quantile 50) p99 $(quantile 99) max $(tail -n 1 /tmp/latency.txt)"
check "every sample read after it was taken" awk '$1 < -0.05 { bad = 1 } END { exit bad }' /tmp/latency.txt
finish
