#!/bin/bash
# In the VM: the tracker unplugged and plugged back CYCLES times (vhci_hcd's detach and
# attach: the kernel removes and re-enumerates the device, hidraw node and all) while
# the real `arkiosk run` draws its screen (headless, no camera: only the tracker comes
# and goes). Each loss and return must be in its event stream, counted, and each on the
# screen; the frames' banners and two frames for OCR go to the results share, where the
# host checks them (tracker_replug_screens.sh).
# usage: tracker_replug.sh ARKIOSK ARKIOSK_USBIP CYCLES
arkiosk=$1 USBIP=$2 cycles=${3:-20}
source "$(dirname "$0")/lib.sh"
load_modules vhci_hcd usbhid hid_generic
keep=$ARKIOSK_VM_RESULTS/tracker_replug
rm -rf "$keep" /tmp/frames /tmp/state
mkdir -p "$keep" /tmp/frames /tmp/state
cat >/tmp/arkiosk.toml <<TOML
[state]
dir = "/tmp/state"
[camera]
source = "file"
file = "/tmp/no-camera-in-this-test.png"
width = 640
height = 480
[display]
backend = "headless"
frames = "/tmp/frames/f-%05d.png"
[appliance]
status_interval_s = 1.0
[render]
# This checks the kernel's devices; shadows only slow the frames TCG draws (docs/models.md).
shadows = false
[world]
scene = "table"
TOML
events=/tmp/events.jsonl
start_usbip /tmp/usbip.jsonl tracker --serial AKT-VM-REPLUG-01
"$arkiosk" --config /tmp/arkiosk.toml --events "$events" run >/tmp/run.json 2>/tmp/run.err &
run_pid=$!

# The tracker's events of TYPE, with their line numbers ("t_ns" and "type" come first,
# the other fields after them in name order).
tracker_events() { grep -n "\"type\":\"$1\"," "$events" 2>/dev/null | grep '"device":"tracker"' || true; }
count() { tracker_events "$1" | grep -c . || true; }
# The line of the Nth event of TYPE for the tracker, and whether a frame follows it.
line_of() { tracker_events "$1" | sed -n "$2p" | cut -d: -f1; }
frame_after() { awk -v l="$1" 'NR > l && /"type":"frame_presented"/ { found = 1; exit } END { exit !found }' "$events"; }
frame_number_after() { awk -v l="$1" 'NR > l && /"type":"frame_presented"/ { sub(/.*"frame":/, ""); sub(/[,}].*/, ""); print; exit }' "$events"; }
connected_n() { [ "$(count device_connected)" -ge "$1" ]; }
lost_n() { [ "$(count device_lost)" -ge "$1" ]; }
shown_after() { local l; l=$(line_of "$1" "$2"); [ -n "$l" ] && frame_after "$l"; }
keep_frame() {  # EVENT N NAME: the first frame drawn after the Nth EVENT, as NAME.png
  local l f
  l=$(line_of "$1" "$2")
  f=$(frame_number_after "$l")
  wait_for 10 test -s "$(printf '/tmp/frames/f-%05d.png' "$((f + 1))")" &&
    cp "$(printf '/tmp/frames/f-%05d.png' "$((f + 1))")" "$keep/$3.png"
}

# The start: 45-60 s under TCG alone, and up to twice that beside the second boot.
wait_for 240 shown_after device_connected 1 || { fail "the appliance never showed the tracker connected within 240 s"; tail -5 /tmp/run.err; }
started=$SECONDS
done_cycles=0
for ((i = 1; i <= cycles; i++)); do
  usbip_say unplug
  wait_for 15 shown_after device_lost "$i" || { fail "cycle $i: the unplug was not noticed and drawn within 15 s"; break; }
  [ "$i" -gt 1 ] || keep_frame device_lost 1 lost || true
  usbip_say replug
  wait_for 20 shown_after device_connected $((i + 1)) || { fail "cycle $i: the replug was not noticed and drawn within 20 s"; break; }
  [ "$i" -gt 1 ] || keep_frame device_connected 2 back || true
  done_cycles=$i
  find /tmp/frames -name 'f-*.png' -mmin -60 -delete  # the guest's tmpfs is its memory
done
echo "$done_cycles unplug/replug cycles in $((SECONDS - started)) s"
kill -TERM "$run_pid"
status=0
wait "$run_pid" || status=$?
stop_usbip || fail "arkiosk-usbip did not stop cleanly"
cp "$events" /tmp/run.json /tmp/run.err /tmp/usbip.jsonl "$keep/"

check "the appliance stopped cleanly on SIGTERM (status $status)" [ "$status" = 0 ]
check "all $cycles cycles" [ "$done_cycles" = "$cycles" ]
check "each unplug noticed once: device_lost counts 1..$cycles" \
  jq -s -e --argjson n "$cycles" '[.[] | select(.type == "device_lost" and .device == "tracker") | .disconnects] == [range(1; $n + 1)]' "$events"
check "each return noticed once: device_connected counts 1..$((cycles + 1))" \
  jq -s -e --argjson n "$cycles" '[.[] | select(.type == "device_connected" and .device == "tracker") | .connects] == [range(1; $n + 2)]' "$events"
check "the run's summary counts them" jq -e --argjson n "$cycles" '.tracker_connects == $n + 1 and .tracker_disconnects == $n' /tmp/run.json
echo "first loss: $(jq -c 'select(.type == "device_lost" and .device == "tracker")' "$events" | head -n 1)"
finish
