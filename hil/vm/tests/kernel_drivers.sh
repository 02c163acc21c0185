#!/bin/bash
# In the VM (hil/vm): the guest runs Debian 12's own kernel, the one unpacked from its
# linux-image package, and the drivers the box uses load from it: USB/IP's vhci_hcd (the
# emulated devices' way in), usbhid and hid-generic (the tracker's hidraw node),
# uvcvideo (a USB camera), hid-cp2112 (the buttons' gpiochip), and bochs, which must bind
# qemu's -vga std and give /dev/dri/card0 (the KMS display).
set -euo pipefail
[ "${ARKIOSK_IN_VM:-}" = 1 ] || { echo "kernel_drivers: runs inside the VM (hil/vm/run)" >&2; exit 2; }
root=$ARKIOSK_VM_KERNEL_MODULES
kver=$(uname -r)
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

[ -f "$root/boot/vmlinuz-$kver" ] || fail "the running kernel $kver is not the unpacked one ($root/boot)"
grep -q 'Debian' /proc/version || fail "/proc/version does not name Debian's build: $(cat /proc/version)"
echo "kernel: $(cat /proc/version)"

for module in vhci_hcd usbhid hid_generic uvcvideo hid_cp2112 bochs; do
  if modprobe -d "$root" "$module"; then
    echo "ok: $module loaded"
  else
    fail "modprobe $module"
  fi
done
[ -w /sys/devices/platform/vhci_hcd.0/attach ] || fail "vhci_hcd has no attach file"
[ -c /dev/hidraw0 ] && fail "a hidraw node exists before any device is attached"
# No udevd in the guest: devtmpfs makes the nodes; wait for bochs to bind and make it.
for _ in $(seq 50); do [ -c /dev/dri/card0 ] && break; sleep 0.1; done
if [ -c /dev/dri/card0 ]; then
  driver=$(basename "$(readlink /sys/class/drm/card0/device/driver)")
  [ "$driver" = bochs-drm ] || fail "card0 is driven by '$driver', not bochs-drm"
  echo "ok: /dev/dri/card0 by $driver, connectors: $(ls /sys/class/drm | grep -c -- '-') ($(cat /sys/class/drm/card0-*/status | tr '\n' ' '))"
else
  fail "no /dev/dri/card0 after loading bochs"
fi
[ "$failures" -eq 0 ] || { echo "kernel_drivers: $failures failures"; exit 1; }
echo "kernel_drivers: all passed"
