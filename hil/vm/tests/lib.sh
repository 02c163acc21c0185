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

# However the test ends, its devices are unplugged: the next test must not find them.
unplug_pids=""
unplug_at_exit() {
  unplug_pids+=" $1"
  trap 'kill $unplug_pids 2>/dev/null || true; wait $unplug_pids 2>/dev/null || true' EXIT
}

# start_device NAME OUT ARGS...: arkiosk-usbip ARGS with a control FIFO, its JSON lines
# in OUT and its messages in OUT.err, known as NAME to device_say and stop_device.
start_device() {
  local name=$1 out=$2
  shift 2
  local control
  control=$(mktemp -u "/tmp/$name-control.XXXXXX")
  mkfifo "$control"
  "$USBIP" "$@" --control "$control" >"$out" 2>"$out.err" &
  printf -v "${name}_pid" %s "$!"
  printf -v "${name}_control" %s "$control"
  printf -v "${name}_out" %s "$out"
  unplug_at_exit "$!"
}
# device_say NAME COMMAND: false if that arkiosk-usbip is gone (a FIFO's writer would
# wait forever for a reader).
device_say() {
  local pid=${1}_pid control=${1}_control out=${1}_out
  kill -0 "${!pid}" 2>/dev/null || { echo "arkiosk-usbip ($1) has ended:"; cat "${!out}.err"; return 1; }
  timeout 5 bash -c 'echo "$1" >"$2"' _ "$2" "${!control}"
}
stop_device() {
  local status=0 pid=${1}_pid out=${1}_out
  device_say "$1" quit || status=1
  wait "${!pid}" || status=$?
  [ "$status" -eq 0 ] || { echo "arkiosk-usbip ($1) ended with status $status:"; cat "${!out}.err"; }
  return "$status"
}

# The tracker: start_usbip OUT ARGS... (ARGS from `tracker`), usbip_say, stop_usbip.
start_usbip() { start_device usbip "$@"; }
usbip_say() { device_say usbip "$1"; }
stop_usbip() { stop_device usbip; }
# The CP2112 with the four buttons (GPIO.0-3: up, down, ok, back): start_buttons OUT,
# buttons_say, stop_buttons.
start_buttons() { start_device buttons "$1" buttons; }
buttons_say() { device_say buttons "$1"; }
stop_buttons() { stop_device buttons; }

# The CP2112's gpiochip (hid-cp2112 bound it): its /dev node, or false.
cp2112_gpiochip() {
  local chip
  for chip in /sys/bus/gpio/devices/gpiochip*; do
    case "$(readlink -f "$chip")" in
      */0003:10C4:EA90.*) [ -c "/dev/${chip##*/}" ] && { echo "/dev/${chip##*/}"; return 0; } ;;
    esac
  done
  return 1
}
