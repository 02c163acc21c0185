#!/bin/bash
# In the VM: 10 s of the tracker at 1 kHz through the kernel (vhci_hcd, usbhid, hidraw)
# into arkiosk's driver. Loss is counted by sequence number, and each missing number is
# accounted for: every one must be a report the firmware refused because the host had
# no IN transfer queued (arkiosk-usbip --refused-log), as a real device would; none may
# vanish in the kernel or the driver. The latency from a report's sample to the driver's
# pose history is printed, against the device clock's true origin (arkiosk-usbip's
# clock_origin_ns: the firmware's clock runs on the guest's CLOCK_MONOTONIC), with the
# driver's own figures.
# usage: tracker_stream.sh ARKIOSK ARKIOSK_USBIP SECONDS
arkiosk=$1 USBIP=$2 seconds=${3:-10}
source "$(dirname "$0")/lib.sh"
load_modules vhci_hcd usbhid hid_generic
start_usbip /tmp/usbip.jsonl tracker --serial AKT-VM-STREAM-01 --refused-log /tmp/refused.txt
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
# The numbers missing between the samples read, against those the firmware refused
# (comm wants both in the same lexical order).
jq -r 'select(.type == "sample") | .sequence' /tmp/stream.jsonl >/tmp/seen.txt
awk 'NR > 1 { d = ($1 - prev + 65536) % 65536; for (k = 1; k < d; k++) print (prev + k) % 65536 } { prev = $1 }' \
  /tmp/seen.txt | sort >/tmp/missing.txt
sort -u /tmp/refused.txt >/tmp/refused.sorted
missing=$(wc -l </tmp/missing.txt)
vanished=$(comm -23 /tmp/missing.txt /tmp/refused.sorted | wc -l)
echo "lost by sequence number: $(jq .lost <<<"$stats") of $((reports + missing)); refused by the firmware (no IN transfer queued): $((missing - vanished)); lost on the way: $vanished"
check "the driver's count of lost reports is the gaps in the sequence" [ "$(jq .lost <<<"$stats")" = "$missing" ]
# A number missing that the firmware sent: lost in the kernel (hidraw's queue of 64
# overflows when its reader falls behind) or in the driver.
check "none lost in the kernel or the driver: every missing number the firmware refused" [ "$vanished" = 0 ]
check "no malformed report" [ "$(jq '[.rejected[]] | add' <<<"$stats")" = 0 ]
check "one connection, no disconnect" [ "$(jq -r '"\(.connects) \(.disconnects)"' <<<"$stats")" = "1 0" ]
# The rate through the kernel: the firmware's 1 kHz, less what TCG's pace costs. 996.8 Hz
# with the host's core to itself (the run docs/hil.md quotes), 568 Hz beside a build on
# the other core: the rate is the emulation's pace, so this asks only that the reports
# flow at more than half of it, and never faster than the firmware sends them.
check "rate $(jq .rate_hz <<<"$stats") Hz: above 500, not above 1000" jq -e '.rate_hz > 500 and .rate_hz < 1005' <<<"$stats"
check "$reports reports in $seconds s" [ "$reports" -ge $((seconds * 500)) ]

# The true latency of each report: read time minus the sample's time on the same clock.
jq -r --argjson origin "$origin" 'select(.type == "sample") | (.read_ns - $origin - .device_time_us * 1000) / 1e6' \
  /tmp/stream.jsonl | sort -g >/tmp/latency.txt
n=$(wc -l </tmp/latency.txt)
quantile() { sed -n "$(((n * $1 + 99) / 100))p" /tmp/latency.txt; }
echo "report -> pose history latency (ms), $n reports: p50 $(quantile 50) p99 $(quantile 99) max $(tail -n 1 /tmp/latency.txt)"
check "every sample read after it was taken" awk '$1 < -0.05 { bad = 1 } END { exit bad }' /tmp/latency.txt
finish
