#!/bin/bash
# In the VM: faulty trackers through the kernel, each a clear error and no crash.
#   stall: after 500 good reports its interrupt endpoint stalls for good (usbhid clears
#          the halt, it stalls again): the driver says the tracker sends nothing and to
#          replug it;
#   malformed: after 500 good reports every report is bad (CRC, quaternion, reserved
#          bits by turns): each is counted by kind and none reaches the pose history
#          (the kernel itself drops a report with an unknown ID and pads a short one, so
#          those never reach a reader as such);
#   broken descriptor: its HID report descriptor ends inside its collection: the
#          kernel's HID core refuses it, no hidraw node appears, and arkiosk says no
#          tracker is attached.
# usage: tracker_faults.sh ARKIOSK ARKIOSK_USBIP
arkiosk=$1 USBIP=$2
source "$(dirname "$0")/lib.sh"
load_modules vhci_hcd usbhid hid_generic
not_crashed() { [ "$1" -lt 128 ]; }  # no signal ended it (128 + signal)

# stream_faulty FAULT SERIAL SECONDS: `arkiosk tracker stream` from a tracker with FAULT;
# its statistics in $stats, its log in /tmp/FAULT.err. Checks that no signal ended it
# and that the device goes away once unplugged.
stream_faulty() {
  local fault=$1 serial=$2 seconds=$3 status=0
  start_usbip "/tmp/$fault.jsonl" tracker --fault "$fault" --serial "$serial"
  wait_for 20 have_tracker_hidraw || { fail "$fault: no hidraw node within 20 s"; finish; }
  "$arkiosk" tracker stream --seconds "$seconds" --rate 1000 >"/tmp/$fault.out" 2>"/tmp/$fault.err" || status=$?
  stop_usbip || fail "$fault: arkiosk-usbip did not stop cleanly"
  check "$fault: arkiosk was not killed by a signal (status $status)" not_crashed "$status"
  check "$fault: the device went away on unplug" wait_for 10 no_tracker
  stats=$(jq -s '.[-1]' "/tmp/$fault.out")
}

echo "--- stall"
stream_faulty stall AKT-VM-STALL-001 4
echo "stats: $(jq -c '{connected, status, reports, disconnects}' <<<"$stats")"
check "it read the reports before the stall" [ "$(jq .reports <<<"$stats")" -ge 400 ]
check "it counts the stalled tracker lost" [ "$(jq -r '"\(.connected) \(.disconnects)"' <<<"$stats")" = "false 1" ]
check "its status says it sends nothing and to replug it" \
  jq -e '.status | test("^tracker AKT-VM-STALL-001 at /dev/hidraw[0-9]+ is connected but has sent nothing for [0-9.]+ s \\(at 1000 Hz\\): its endpoint may be stalled or its firmware hung; unplug it and plug it in again$")' <<<"$stats"
check "the warning is logged" grep -q 'is connected but has sent nothing for' /tmp/stall.err

echo "--- malformed"
stream_faulty malformed AKT-VM-BAD-0001 3
echo "stats: $(jq -c '{connected, reports, lost, rejected}' <<<"$stats")"
for kind in crc quaternion reserved_bits; do
  check "reports with a bad $kind are counted: $(jq ".rejected.$kind" <<<"$stats")" [ "$(jq ".rejected.$kind" <<<"$stats")" -gt 50 ]
done
check "no bad one was taken: $(jq .reports <<<"$stats") accepted, the good ones before" [ "$(jq .reports <<<"$stats")" -le 500 ]
check "it stays connected (bad reports are not a lost device)" [ "$(jq .connected <<<"$stats")" = true ]

echo "--- broken report descriptor"
dmesg -c >/dev/null
start_usbip /tmp/broken.jsonl tracker --fault broken-descriptor --serial AKT-VM-DESC-001
wait_for 20 tracker_usb_dir >/dev/null || { fail "the device did not enumerate within 20 s"; finish; }
sleep 2  # the HID core's probe
check "no hidraw node for a descriptor the kernel refused" bash -c '! ls /sys/bus/hid/devices/0003:1209:000A.*/hidraw 2>/dev/null | grep -q hidraw'
echo "kernel: $(dmesg | grep -i -E 'hid|usb 1-' | tail -n 4 | tr '\n' '|')"
status=0
list=$("$arkiosk" tracker list 2>/tmp/broken.err) || status=$?
check "arkiosk tracker list was not killed by a signal (status $status)" not_crashed "$status"
check "it lists no tracker" [ "$(jq length <<<"$list")" = 0 ]
echo "arkiosk tracker list: $(tr '\n' '|' </tmp/broken.err)"
# libusb sees the device below the HID layer: the message says what is wrong and where.
unbound='a tracker \(USB 1209:000a\) is on USB \(bus [0-9]+ port [0-9.]+\) but has no HID node: the kernel.s HID driver did not take it'
check "it says the tracker is on USB without a HID node" grep -E -q "$unbound" /tmp/broken.err
status=0
"$arkiosk" tracker info >/dev/null 2>/tmp/broken-info.err || status=$?
check "arkiosk tracker info fails (status $status), not by a signal" [ "$status" = 1 ]
check "with the same message" grep -E -q "$unbound" /tmp/broken-info.err
stop_usbip || fail "arkiosk-usbip did not stop cleanly"
finish
