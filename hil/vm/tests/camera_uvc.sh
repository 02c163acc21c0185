#!/bin/bash
# In the VM: a USB webcam through the kernel's UVC stack. arkiosk-usbip presents a UVC
# 1.1 camera (YUYV, MJPEG and NV12, 640x480 and 1280x720, bulk) streaming the emulated
# world's table frame; uvcvideo binds it, libcamera's UVC pipeline handler finds it, and
# arkiosk's libcamera source hands its YUYV out as it is and decodes its MJPEG into RGB24.
#   1. `camera list` names it; `camera grab` in each format and size: the grabs and what
#      the camera sent go to the results share, where the host compares them
#      (camera_uvc_frames.sh).
#   2. The real `arkiosk run` on it (MJPEG 1280x720, the keyed output), with the tracker
#      and the buttons on USB/IP too: its Fig. 5.1 snapshot, checked on the host against
#      the truth of the table scene as the figure scenario checks it.
#   3. The camera unplugged mid-stream and plugged back: lost and back in the event
#      stream, the loss on screen (the band), frames again after it.
# The run is ARKIOSK_GPIOD2's, the program of the ci-gpiod2 build, when there is one:
# its buttons then read the CP2112's gpiochip through libgpiod 2 (the box's), and OK and
# Back pressed on the emulated chip open and close the menu (buttons_cp2112 runs the
# ci build's, on libgpiod 1.6).
# usage: camera_uvc.sh ARKIOSK ARKIOSK_USBIP WORLD_PNG TRAJECTORY UDEV_ROOT [ARKIOSK_GPIOD2]
arkiosk=$1 USBIP=$2 world=$3 trajectory=$4 udev_root=$5 arkiosk_gpiod2=${6:-}
source "$(dirname "$0")/lib.sh"
load_modules vhci_hcd uvcvideo usbhid hid_generic hid_cp2112
keep=$ARKIOSK_VM_RESULTS/camera_uvc
rm -rf "$keep" /tmp/state
mkdir -p "$keep" /tmp/state
export LIBCAMERA_LOG_LEVELS='*:WARN'

firmware_node_above_vhci || { fail "could not give /sys/devices/platform a firmware node"; finish; }
start_udevd "$udev_root" || { fail "no udevd"; finish; }
start_camera "$keep/camera.jsonl" --image "$world" --save "$keep"
wait_for 20 uvc_camera_ready >/dev/null || { fail "uvcvideo made no video node and media device within 20 s"; finish; }
udev_settle || fail "udevd did not settle within 20 s"
echo "uvcvideo: $(uvc_camera_ready) at $(readlink -f "$(uvc_camera_ready)/device")"

"$arkiosk" camera list >"$keep/list.json" 2>"$keep/list.err" || true
cat "$keep/list.json"
check "libcamera lists the webcam: one camera, external, its model the USB product, its id ending in 1209:000c" \
  jq -e 'length == 1 and .[0].location == "external" and (.[0].model | startswith("arkiosk emulated webcam"))
         and (.[0].id | endswith("-1209:000c"))' "$keep/list.json"

# Each format and size, a grab after three frames dropped.
for spec in "YUYV 640 480 YUYV" "YUYV 1280 720 YUYV" "MJPEG 640 480 RGB24" "MJPEG 1280 720 RGB24"; do
  read -r format width height delivered <<<"$spec"
  printf '[camera]\nsource = "libcamera"\nformat = "%s"\nwidth = %s\nheight = %s\n' "$format" "$width" "$height" \
    >/tmp/grab.toml
  grab="$keep/grab-$format-${width}x$height"
  status=0
  timeout 60 "$arkiosk" --config /tmp/grab.toml camera grab --skip 3 --out "$grab.png" >"$grab.json" 2>"$grab.err" ||
    status=$?
  check "grab $format ${width}x$height: status 0, a $delivered frame of that size, the fourth or later" \
    bash -c '[ "$1" = 0 ] && jq -e --arg f "$2" --argjson w "$3" --argjson h "$4" \
             ".format == \$f and .width == \$w and .height == \$h and .sequence >= 3" "$5"' \
    _ "$status" "$delivered" "$width" "$height" "$grab.json"
  [ "$status" = 0 ] || { echo "grab $format ${width}x$height: status $status:"; tail -n 3 "$grab.err"; }
done

# The appliance on the webcam, the tracker and the buttons, all through the kernel.
# One after the other: each takes the first free port it reads in vhci_hcd's status.
start_buttons /tmp/buttons.jsonl
wait_for 20 cp2112_gpiochip >/dev/null || fail "no gpiochip from hid-cp2112 within 20 s"
chip=$(cp2112_gpiochip || true)
start_usbip /tmp/usbip.jsonl tracker --trajectory "$trajectory" --serial AKT-VM-CAMERA-01
{
  printf '[camera]\nsource = "libcamera"\nformat = "MJPEG"\nwidth = 1280\nheight = 720\n'
  printf '[render]\nocclusion = "model"\noutput = "alpha"\n'
  printf '[state]\ndir = "/tmp/state"\n[display]\nbackend = "headless"\n[appliance]\nstatus_interval_s = 2.0\n'
  printf '[world]\nscene = "table"\n'
  cp2112_buttons_table "$chip"
} >/tmp/arkiosk.toml
events=/tmp/events.jsonl
runner=$arkiosk
if [ -x "$arkiosk_gpiod2" ]; then runner=$arkiosk_gpiod2; else
  echo "note: no ci-gpiod2 build ($arkiosk_gpiod2), so the run's buttons are on the ci build's libgpiod"; fi
"$runner" --config /tmp/arkiosk.toml --events "$events" run --snapshot fig-5.1=2 --snapshot-dir "$keep" \
  >/tmp/run.json 2>/tmp/run.err &
run_pid=$!

# The camera's events of TYPE, with line numbers; the Nth one's line; the first frame
# drawn after line L whose banner says (or, with -v, does not say) the camera is missing.
camera_events() { grep -n "\"type\":\"$1\"," "$events" 2>/dev/null | grep '"device":"camera"' || true; }
line_of() { camera_events "$1" | sed -n "$2p" | cut -d: -f1; }
frame_after() { tail -n +"$(($1 + 1))" "$events" | grep '"type":"frame_presented"' | grep "$2" | head -n 1; }
snapshot_taken() { grep -q '"type":"snapshot"' "$events" 2>/dev/null; }
shown_missing() { local l; l=$(line_of device_lost 1); [ -n "$l" ] && [ -n "$(frame_after "$l" 'Camera missing')" ]; }
back_with_frames() {  # connected again, and a frame drawn from a camera frame captured since
  local l t
  l=$(line_of device_connected 2)
  [ -n "$l" ] || return 1
  t=$(sed -n "${l}p" "$events" | jq '.t_ns')
  # any(inputs; ...): jq 1.6's -e judges the last input alone, so select() over the
  # stream failed whenever a status line came after the frame (a fresh-clone run failed so).
  tail -n +"$((l + 1))" "$events" | jq -n -e --argjson t "$t" \
    'any(inputs; .type == "frame_presented" and .capture_ns != null and .capture_ns > $t)' >/dev/null 2>&1
}

# The start: 45-60 s under TCG alone, and up to twice that beside the second boot.
wait_for 240 snapshot_taken || { fail "no Fig. 5.1 snapshot within 240 s"; tail -5 /tmp/run.err; }
check "the camera came up once, as MJPEG 1280x720 decoded into RGB24" \
  jq -s -e '[.[] | select(.type == "device_connected" and .device == "camera")] | length == 1 and
            (.[0].source | test("1280x720 MJPEG, decoded into RGB24"))' "$events"
check "no device is missing when the figure is taken (an empty band)" \
  jq -s -e '[.[] | select(.type == "snapshot")][0].frame as $f |
            [.[] | select(.type == "frame_presented" and .frame == $f)][0].banner == []' "$events"

# OK opens the menu and Back closes it, through hid-cp2112's polling (about 44 ms).
menu_is() { grep '"type":"frame_presented"' "$events" | tail -n 1 | grep -q "\"menu\":\"$1\""; }
buttons_say "press ok 150 5" || fail "the buttons' arkiosk-usbip is gone"
wait_for 30 menu_is top || fail "OK pressed on the CP2112 did not open the menu within 30 s"
buttons_say "press back 150 5" || fail "the buttons' arkiosk-usbip is gone"
wait_for 30 menu_is closed || fail "Back pressed on the CP2112 did not close the menu within 30 s"
check "each press came through as one press and one release" \
  jq -s -e '[.[] | select(.type == "button") | [.button, .action]] ==
            [["ok", "press"], ["ok", "release"], ["back", "press"], ["back", "release"]]' "$events"

camera_say unplug || fail "the camera's arkiosk-usbip is gone"
unplugged=$SECONDS
wait_for 30 shown_missing || fail "the unplug was not noticed and drawn within 30 s"
echo "unplug noticed and drawn in $((SECONDS - unplugged)) s: $(camera_events device_lost | head -n 1 | cut -d: -f2-)"
camera_say replug || fail "the camera's arkiosk-usbip is gone"
replugged=$SECONDS
{ wait_for 20 uvc_camera_ready >/dev/null && udev_settle; } || fail "the camera's nodes were not back and settled within 40 s"
wait_for 40 back_with_frames || fail "the camera was not back, with new frames drawn, within 40 s of the replug"
echo "back with frames in $((SECONDS - replugged)) s: $(camera_events device_connected | sed -n 2p | cut -d: -f2-)"

kill -TERM "$run_pid" 2>/dev/null || true  # gone already: its status says how
status=0
wait "$run_pid" || status=$?
cp "$events" /tmp/run.json /tmp/run.err "$keep/" || true
stop_camera || fail "arkiosk-usbip (camera) did not stop cleanly"
stop_buttons || true
stop_usbip || true
stop_udevd

check "the appliance stopped cleanly on SIGTERM (status $status)" [ "$status" = 0 ]
check "the loss counted once, the return once: device_lost 1, device_connected 1 and 2" \
  jq -s -e '[.[] | select(.device == "camera" and (.type == "device_lost" or .type == "device_connected")) |
             [.type, .connects, .disconnects]] == [["device_connected", 1, 0], ["device_lost", 1, 1],
                                                   ["device_connected", 2, 1]]' "$events"
check "the band named the camera while it was gone" \
  jq -s -e 'any(.[]; .type == "frame_presented" and any(.banner[]; startswith("Camera missing: ")))' "$events"
check "the webcam counted a stream for each grab and one for the run before and after the replug" \
  jq -s -e '.[-1].event == "stopped" and .[-1].streams >= 6 and .[-1].refused == 0' "$keep/camera.jsonl"
if [ -x "$arkiosk_gpiod2" ]; then
  check "the run's buttons were on libgpiod 2 ($(jq -r .buttons_library /tmp/run.json 2>/dev/null || true))" \
    jq -e '.buttons_library | startswith("libgpiod 2.")' /tmp/run.json
fi
echo "camera: $(tail -n 1 "$keep/camera.jsonl")"
echo "run: $(jq -c '{frames, camera_frames}' /tmp/run.json 2>/dev/null || true)"
finish
