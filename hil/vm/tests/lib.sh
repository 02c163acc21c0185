# Sourced by the guest tests (hil/vm/tests/*.sh): checks, the drivers, the USB/IP
# server. The guest has no udevd and no Python worth starting (4-27 s under TCG): jq
# reads the JSON.
set -euo pipefail
[ "${ARKIOSK_IN_VM:-}" = 1 ] || { echo "$0: runs inside the VM (hil/vm/run)" >&2; exit 2; }
test_name=$(basename "$0" .sh)
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
ok() { echo "ok: $*"; }
# check DESCRIPTION COMMAND...: ok or FAIL by the command's status.
check() {
  local what=$1
  shift
  if "$@" >/dev/null; then ok "$what"; else fail "$what"; fi
}
finish() {
  if [ "$failures" -eq 0 ]; then
    echo "$test_name: all passed"
  else
    echo "$test_name: $failures failed"
    exit 1
  fi
}

load_modules() {
  local module
  for module in "$@"; do
    modprobe -d "$ARKIOSK_VM_KERNEL_MODULES" "$module" || { echo "$test_name: cannot load $module"; exit 1; }
  done
}

# wait_for SECONDS COMMAND...: until COMMAND succeeds; false after SECONDS.
wait_for() {
  local deadline=$((SECONDS + $1))
  shift
  until "$@"; do
    [ "$SECONDS" -lt "$deadline" ] || return 1
    sleep 0.05
  done
}

# The tracker's USB device in sysfs (by its VID:PID), and its hidraw node.
tracker_usb_dir() {
  local d
  for d in /sys/bus/usb/devices/*; do
    [ "$(cat "$d/idVendor" 2>/dev/null)" = 1209 ] && [ "$(cat "$d/idProduct" 2>/dev/null)" = 000a ] &&
      { echo "$d"; return 0; }
  done
  return 1
}
tracker_hidraw() {
  local node
  node=$(ls -d /sys/bus/hid/devices/0003:1209:000A.*/hidraw/hidraw* 2>/dev/null | head -n 1) || true
  [ -n "$node" ] && [ -c "/dev/${node##*/}" ] && echo "/dev/${node##*/}"
}
have_tracker_hidraw() { tracker_hidraw >/dev/null; }
no_tracker() { ! tracker_usb_dir >/dev/null && ! have_tracker_hidraw; }

# start_usbip OUT ARGS...: arkiosk-usbip ARGS with a control FIFO ($usbip_control), its
# JSON lines in OUT and its messages in OUT.err. stop_usbip quits it.
start_usbip() {
  local out=$1
  shift
  usbip_control=$(mktemp -u /tmp/usbip-control.XXXXXX)
  mkfifo "$usbip_control"
  "$USBIP" "$@" --control "$usbip_control" >"$out" 2>"$out.err" &
  usbip_pid=$!
  usbip_out=$out
  # However the test ends, the device is unplugged: the next test must not find it.
  trap 'kill "$usbip_pid" 2>/dev/null; wait "$usbip_pid" 2>/dev/null' EXIT
}
# A command to arkiosk-usbip; false if it is gone (a FIFO's writer would wait forever
# for a reader).
usbip_say() {
  kill -0 "$usbip_pid" 2>/dev/null || { echo "arkiosk-usbip has ended:"; cat "$usbip_out.err"; return 1; }
  timeout 5 bash -c 'echo "$1" >"$2"' _ "$1" "$usbip_control"
}
stop_usbip() {
  local status=0
  usbip_say quit || status=1
  wait "$usbip_pid" || status=$?
  trap - EXIT
  [ "$status" -eq 0 ] || { echo "arkiosk-usbip ended with status $status:"; cat "$usbip_out.err"; }
  return "$status"
}
