#!/bin/bash
# In the VM: the webcam's frames drawn on virtio-gpu with no copy. The boot has qemu's
# virtio-gpu as its second head (hil/vm/run --gpu both): virtio_gpu gives a card with
# PRIME, and Mesa's kms_swrast on it offers EGL_EXT_image_dma_buf_import. The emulated
# UVC camera streams YUYV (a webcam's format, which the renderer samples itself, and
# which llvmpipe samples right from an imported buffer; its NV12 it does not: the
# renderer uploads those, docs/rendering.md), and `render show` shows it on that card twice:
#   1. camera.buffers = "display": the frames live in the card's own dumb buffers, which
#      uvcvideo fills through V4L2's DMABUF import; every frame is an imported EGLImage
#      (imported > 0, uploaded 0).
#   2. camera.buffers = "camera": uvcvideo's own (vmalloc) buffers, which virtio-gpu on
#      Linux 6.1 cannot import (no foreign PRIME import: ENODEV); the renderer says so
#      once per buffer and uploads the mapped frames instead (refused > 0, imported 0).
# Both screens are grabbed (qemu's screendump of the 'virtio' head); the host compares
# them with each other and with the picture the camera sent (camera_zero_copy_screens.sh).
# usage: camera_zero_copy.sh ARKIOSK ARKIOSK_USBIP WORLD_PNG UDEV_ROOT
arkiosk=$1 USBIP=$2 world=$3 udev_root=$4
source "$(dirname "$0")/lib.sh"
load_modules vhci_hcd uvcvideo virtio_gpu
keep=$ARKIOSK_VM_RESULTS/camera_zero_copy
rm -rf "$keep"
mkdir -p "$keep"
export LIBCAMERA_LOG_LEVELS='*:WARN'

# virtio-gpu's card: the one whose DRM driver is virtio_gpu (bochs-drm may hold card0;
# the card's device is the PCI function, whose driver is virtio-pci, so ask DRM itself).
mountpoint -q /sys/kernel/debug || mount -t debugfs none /sys/kernel/debug
virtio_card() {
  local c
  for c in /sys/class/drm/card[0-9]; do
    grep -q '^virtio_gpu ' "/sys/kernel/debug/dri/${c##*card}/name" 2>/dev/null && [ -c "/dev/dri/${c##*/}" ] &&
      { echo "${c##*/}"; return 0; }
  done
  return 1
}
wait_for 10 virtio_card >/dev/null || { fail "virtio_gpu made no card within 10 s (is the boot --gpu both?)"; finish; }
card=$(virtio_card)
minor=${card#card}
echo "virtio-gpu: /dev/dri/$card"
state=/sys/kernel/debug/dri/$minor/state

firmware_node_above_vhci || { fail "could not give /sys/devices/platform a firmware node"; finish; }
start_udevd "$udev_root" || { fail "no udevd"; finish; }
start_camera "$keep/camera.jsonl" --image "$world" --save "$keep"
wait_for 20 uvc_camera_ready >/dev/null || { fail "uvcvideo made no video node and media device within 20 s"; finish; }
udev_settle || fail "udevd did not settle within 20 s"

ppm_size() { sed -n 2p "$1" 2>/dev/null | tr ' ' x; }
# grab NAME: the virtio head's picture once it is in the CRTC's mode (qemu shows a
# 720x400 placeholder while virtio-gpu's scanout changes resource) and not the console's
# black (a flip qemu has not shown yet: the scene is bright), as KEEP/NAME.ppm.
grab_once() {  # NAME: one screendump of the virtio head, as KEEP/NAME.ppm
  # Written whole, then named: the host reads the head from the request as it appears.
  echo virtio >"$ARKIOSK_VM_RESULTS/screendump/$1.part" && mv "$ARKIOSK_VM_RESULTS/screendump/$1.part" "$ARKIOSK_VM_RESULTS/screendump/$1.request"
  wait_for 30 test -f "$ARKIOSK_VM_RESULTS/screendump/$1.ppm" &&
    mv "$ARKIOSK_VM_RESULTS/screendump/$1.ppm" "$keep/$1.ppm"
}
grab() {
  local try
  for try in 1 2 3 4 5 6; do
    if ! grab_once "$1"; then
      fail "the host made no screendump '$1' within 30 s ($(cat "$ARKIOSK_VM_RESULTS/screendump/$1.failed" 2>/dev/null))"
      return
    fi
    if [ "$(ppm_size "$keep/$1.ppm")" != "$(crtc_mode)" ]; then
      echo "$1: grab $try is $(ppm_size "$keep/$1.ppm"), the CRTC runs $(crtc_mode): again in 1 s"
    elif [ "$(tr -d '\000' <"$keep/$1.ppm" | wc -c)" -lt "$(($(stat -c %s "$keep/$1.ppm") / 2))" ]; then
      echo "$1: grab $try is mostly black, the console's (a flip qemu has not shown yet): again in 1 s"
    else
      return 0
    fi
    sleep 1
  done
  fail "$1: no grab of arkiosk's frames in the CRTC's mode $(crtc_mode) in 6 tries"
}

# show NAME BUFFERS: `render show` of the table scene over the webcam, on the virtio
# card, until SIGTERM; the screen grabbed once arkiosk's frames are on it.
show() {
  local name=$1 buffers=$2 pid status
  printf '[camera]\nsource = "libcamera"\nformat = "YUYV"\nwidth = 1280\nheight = 720\nbuffers = "%s"\n' "$buffers" \
    >"$keep/$name.toml"
  printf '[display]\nbackend = "kms"\ndevice = "/dev/dri/%s"\n' "$card" >>"$keep/$name.toml"
  "$arkiosk" --config "$keep/$name.toml" render show --scene table --camera libcamera --frames 100000 --spin 0 \
    >"$keep/$name.json" 2>"$keep/$name.err" &
  pid=$!
  # The first frame takes 3-20 s under TCG while llvmpipe compiles its shaders.
  if wait_for 120 owned_by_arkiosk; then
    sleep 2  # frames that followed others
    grab "$name"
  else
    fail "$name: arkiosk's frames never reached virtio-gpu's plane: $(tail -n 3 "$keep/$name.err")"
  fi
  kill -TERM "$pid" 2>/dev/null || true
  status=0
  wait "$pid" || status=$?
  [ "$status" -eq 0 ] && ok "$name: SIGTERM ended it with status 0" ||
    fail "$name: status $status after SIGTERM: $(tail -n 3 "$keep/$name.err")"
  echo "$name: $(jq -c '{frames, camera, camera_frames}' "$keep/$name.json" 2>/dev/null || head -c 300 "$keep/$name.json")"
}

show zero_copy display
check "buffers from the display: the camera filled the card's buffers and every frame was imported, none uploaded" \
  jq -e '(.camera | test("YUYV") and test("of the display.s buffers")) and .camera_frames.imported > 0 and
         .camera_frames.uploaded == 0 and .camera_frames.refused == 0' "$keep/zero_copy.json"
show copied camera
check "the camera's own buffers: the import refused on virtio-gpu, said once per buffer, the frames uploaded" \
  jq -e '(.camera | test("of the camera.s buffers")) and .camera_frames.imported == 0 and
         .camera_frames.refused >= 1 and .camera_frames.refused <= 8 and .camera_frames.uploaded > 0 and
         (.camera_frames.refusal | test("EGL refused to import"))' "$keep/copied.json"

stop_camera || fail "arkiosk-usbip (camera) did not stop cleanly"
stop_udevd
check "the webcam streamed YUYV 1280x720 for both runs" \
  jq -s -e '[.[] | select(.event == "stream")][0].format == "yuyv" and .[-1].streams >= 2' "$keep/camera.jsonl"
finish
