# Sourced by the guest tests (hil/vm/tests/*.sh): checks, the drivers, the USB/IP
# server. The guest has no udevd (camera_uvc starts one) and no Python worth starting
# (4-27 s under TCG): jq reads the JSON.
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

# However the test ends, its devices are unplugged and a udevd it started ends: the next
# test must not find them.
unplug_pids=""
udevadm=""
at_exit() {
  [ -z "$unplug_pids" ] || { kill $unplug_pids 2>/dev/null || true; wait $unplug_pids 2>/dev/null || true; }
  [ -z "$udevadm" ] || "$udevadm" control --exit 2>/dev/null || true
}
trap at_exit EXIT
unplug_at_exit() { unplug_pids+=" $1"; }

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

# The configuration's [buttons] table for the CP2112's four buttons on CHIP (Up, Down, OK,
# Back on GPIO.0-3, to ground).
cp2112_buttons_table() {
  printf '[buttons]\nchip = "%s"\nup = "0"\ndown = "1"\nok = "2"\nback = "3"\nactive_low = true\n' "$1"
}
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

# The webcam (a UVC 1.1 camera): start_camera OUT ARGS... (ARGS from `camera`),
# camera_say, stop_camera.
start_camera() {
  local out=$1
  shift
  start_device camera "$out" camera "$@"
}
camera_say() { device_say camera "$1"; }
stop_camera() { stop_device camera; }
# uvcvideo has bound the webcam: its capture node's sysfs entry (the first video node
# uvcvideo drives whose /dev node is there, and a media device), or false.
uvc_camera_ready() {
  local node
  ls /sys/bus/media/devices/media* >/dev/null 2>&1 || return 1
  for node in /sys/class/video4linux/video*; do
    [ "$(basename "$(readlink -f "$node/device/driver")")" = uvcvideo ] && [ -c "/dev/${node##*/}" ] &&
      { echo "$node"; return 0; }
  done
  return 1
}

# What libcamera (0.0.3 here, and up to 0.7) needs to list a UVC camera and see it go,
# and this guest lacks, being without udevd and without firmware that describes its USB
# controller:
# 1. udevd: libcamera enumerates only the devices udev has initialised (its database in
#    /run/udev/data) and hears of an unplug from udev's monitor. Without it, libcamera
#    0.0.3 finds no camera, and a camera unplugged while open is stopped with its
#    requests still queued, which aborts the process (pipeline_handler.cpp: "assertion
#    data->queuedRequests_.empty() failed in stop()"); told by udev, it refuses the stop
#    of a disconnected camera. start_udevd runs Debian 12's own (the udev package
#    unpacked by scripts/side-packages, ROOT its folder) with no rules, which is enough
#    for that; stop_udevd ends it.
start_udevd() {
  ln -sf "$1/bin/udevadm" /run/systemd-udevd  # udevadm is udevd by the name it runs as
  /run/systemd-udevd --daemon --resolve-names=never 2>/tmp/udevd.err
  udevadm=$1/bin/udevadm
  wait_for 10 test -S /run/udev/control || { echo "udevd did not start:"; cat /tmp/udevd.err; return 1; }
}
udev_settle() { "$udevadm" settle --timeout=20; }
stop_udevd() { [ -z "$udevadm" ] || "$udevadm" control --exit 2>/dev/null || true; udevadm=""; }
# 2. a firmware node above the camera: the UVC pipeline handler names a camera after its
#    nearest ancestor with an ACPI path or a device-tree node (a PC's xHCI or a Pi's
#    dwc2 has one). vhci_hcd, a platform device the module makes itself, has none, so
#    /sys/devices/platform is given one: a tmpfs with firmware_node/path, each real
#    entry bind-mounted back over it (sysfs itself takes no new files). Once a boot,
#    and never undone: a platform device made after it would not show, so the test that
#    calls it runs last in its boot.
firmware_node_above_vhci() {
  local entry
  [ -e /sys/devices/platform/firmware_node/path ] && return 0
  mkdir -p /run/platform-with-node /run/platform-real
  mount -t tmpfs platform-with-node /run/platform-with-node
  for entry in /sys/devices/platform/*; do
    if [ -d "$entry" ]; then mkdir "/run/platform-with-node/${entry##*/}"; else touch "/run/platform-with-node/${entry##*/}"; fi
  done
  mkdir /run/platform-with-node/firmware_node
  echo '\_SB_.USBIP' >/run/platform-with-node/firmware_node/path
  mount --bind /sys/devices/platform /run/platform-real
  mount --bind /run/platform-with-node /sys/devices/platform
  for entry in /run/platform-real/*; do mount --bind "$entry" "/sys/devices/platform/${entry##*/}"; done
}

# The KMS card's atomic state as the kernel has it now ($state: debugfs dri/N/state, set
# by the test): the primary plane's framebuffer id and the process that made it, the
# CRTC's mode; owned_by_arkiosk: arkiosk's buffers are on the plane.
plane_fb() { awk '/^plane\[/ { p = 1 } p && /^\tfb=/ { sub(/.*fb=/, ""); print; exit }' "$state"; }
fb_owner() { awk '/^plane\[/ { p = 1 } p && /allocated by/ { sub(/.*= */, ""); print; exit }' "$state"; }
crtc_mode() { sed -n 's/^\tmode: "\([^"]*\)".*/\1/p' "$state" | head -n 1; }
owned_by_arkiosk() { [ "$(fb_owner)" = arkiosk ]; }  # the comm of the process that made it
