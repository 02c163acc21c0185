#!/bin/bash
# On the host, after camera_zero_copy.sh ran in the VM: do virtio-gpu's screens show the
# webcam's frames? The reference is `render show` of the same scene on the headless
# display over the frame the camera sent (its YUYV decoded here, webcam_picture.py), run
# under qemu-x86_64 -cpu qemu64 as display_kms_screens.sh does; each grab must match it
# (screen_matches.py: 99 % of pixels within 2 levels, after the letterbox), the
# zero-copy one (sampled by Mesa from the imported buffers) and the copied one (uploaded
# planes, arkiosk's own shader) alike.
# usage: camera_zero_copy_screens.sh RESULTS/camera_zero_copy ARKIOSK
set -u
keep=$1 arkiosk=$2
here=$(cd "$(dirname "$0")" && pwd)
failures=0
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
/usr/bin/python3 "$here/webcam_picture.py" yuyv "$keep/yuyv-1280x720.yuyv" 1280 720 "$scratch/camera.png" ||
  { echo "FAIL: the camera's YUYV frame could not be decoded"; exit 1; }
timeout 60 qemu-x86_64 -cpu qemu64 "$arkiosk" render show --display headless --scene table --spin 0 \
  --camera "file:$scratch/camera.png" --frames 1 --frames-out "$scratch/reference-%d.png" \
  >/dev/null 2>"$scratch/reference.err" ||
  { echo "FAIL: the headless reference: $(tail -n 3 "$scratch/reference.err")"; exit 1; }
for grab in zero_copy copied; do
  if /usr/bin/python3 "$here/screen_matches.py" "$keep/$grab.ppm" "$scratch/reference-0.png"; then
    echo "ok: $grab shows the camera's frame under the scene as the headless render does"
  else
    echo "FAIL: $grab does not show the headless render over the camera's frame"
    failures=$((failures + 1))
  fi
done
[ "$failures" -eq 0 ] || exit 1
