#!/bin/bash
# In the VM: the tracker on the kernel's USB stack. arkiosk-usbip presents it to
# vhci_hcd; the kernel enumerates it (its descriptors are the firmware's), usbhid and
# hid-generic bind it and make its hidraw node; arkiosk's hidapi driver (hidraw
# backend, libudev reading sysfs) lists it and does the feature-report handshake.
# usage: tracker_enumeration.sh ARKIOSK ARKIOSK_USBIP
arkiosk=$1 USBIP=$2
source "$(dirname "$0")/lib.sh"
load_modules vhci_hcd usbhid hid_generic
check "no tracker before it is plugged in" no_tracker

attached_at=$(date +%s%N)
start_usbip /tmp/usbip.jsonl tracker --serial AKT-VM-ENUM-0001
if ! wait_for 20 have_tracker_hidraw; then
  fail "no hidraw node for 1209:000a within 20 s"
  dmesg | tail -n 20
  finish
fi
echo "hidraw node $(tracker_hidraw) $((($(date +%s%N) - attached_at) / 1000000)) ms after arkiosk-usbip started"
usb=$(tracker_usb_dir)
attr() { cat "$usb/$1"; }
check "bcdDevice is the firmware's version 1.00" [ "$(attr bcdDevice)" = 0100 ]
check "manufacturer string" [ "$(attr manufacturer)" = arkiosk ]
check "product string" [ "$(attr product)" = "arkiosk 6D tracker" ]
check "serial string" [ "$(attr serial)" = AKT-VM-ENUM-0001 ]
check "full speed (12 Mb/s)" [ "$(attr speed)" = 12 ]
check "configured (bConfigurationValue 1)" [ "$(attr bConfigurationValue)" = 1 ]
interface=$(ls -d "$usb"/*:1.0)
check "interface 0 is HID (class 03)" [ "$(cat "$interface/bInterfaceClass")" = 03 ]
check "usbhid drives interface 0" [ "$(basename "$(readlink "$interface/driver")")" = usbhid ]
ep=$interface/ep_81
check "endpoint 0x81 is interrupt IN" [ "$(cat "$ep/type")" = Interrupt -a "$(cat "$ep/direction")" = in ]
check "endpoint 0x81: 64-byte packets every 1 ms" [ "$(cat "$ep/wMaxPacketSize")" = 0040 -a "$(cat "$ep/interval")" = 1ms ]
hid=$(ls -d /sys/bus/hid/devices/0003:1209:000A.*)
check "hid-generic binds the HID device" [ "$(basename "$(readlink "$hid/driver")")" = hid-generic ]
check "the kernel's copy of the report descriptor is 47 bytes" [ "$(wc -c <"$hid/report_descriptor")" = 47 ]

list=$("$arkiosk" tracker list 2>/tmp/list.err) || { fail "arkiosk tracker list failed"; cat /tmp/list.err; }
echo "arkiosk tracker list: $list"
check "arkiosk tracker list finds one tracker" [ "$(jq length <<<"$list")" = 1 ]
check "at the kernel's hidraw node" [ "$(jq -r '.[0].path' <<<"$list")" = "$(tracker_hidraw)" ]
check "with its serial" [ "$(jq -r '.[0].serial' <<<"$list")" = AKT-VM-ENUM-0001 ]
info=$("$arkiosk" tracker info 2>/tmp/info.err) || { fail "arkiosk tracker info failed"; cat /tmp/info.err; }
echo "arkiosk tracker info: $(jq -c . <<<"$info")"
check "the handshake (GET_FEATURE INFO over ep0) gives protocol 1" [ "$(jq .protocol_version <<<"$info")" = 1 ]
check "firmware 1.0, 3 receivers, 1000 Hz" \
  [ "$(jq -r '"\(.firmware_version) \(.receivers) \(.rate_hz)"' <<<"$info")" = "1.0 3 1000" ]

stop_usbip || fail "arkiosk-usbip did not stop cleanly"
check "the node and the USB device are gone once it is unplugged" wait_for 10 no_tracker
finish
