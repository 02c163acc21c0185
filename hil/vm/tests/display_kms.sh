#!/bin/bash
# In the VM: the KMS display through the kernel's DRM. qemu's -vga std is bound by
# bochs-drm (/dev/dri/card0, one connector Virtual-1, preferred mode 1280x800, the
# console's fbcon on it); Mesa's kms_swrast gives GBM and EGL/GLES on llvmpipe
# (docs/display.md). What this checks, from the kernel's own atomic state
# (debugfs dri/0/state) and the virtual monitor's picture (qemu's screendump, asked of
# the host through the results share, hil/vm/run):
#   - a mode the connector does not offer is refused with the list of those it does,
#     and the screen is left as it was;
#   - `render show` at the preferred mode (auto: 1280x800, the 1280x720 frame 1:1 with
#     bars) and `arkiosk run --display kms` at an explicit 1024x768 (scaled by 0.8): the
#     mode the CRTC runs is the one asked for, the plane scans out arkiosk's buffers,
#     its frames flipped (each atomic commit's out-fence signalled); SIGTERM ends each with status 0 and
#     puts the console's framebuffer and mode back on the CRTC.
# The grabs are compared on the host with the headless render of the same frames
# (display_kms_screens.sh: pixel levels, after the letterbox and scaling each mode implies).
# usage: display_kms.sh ARKIOSK
arkiosk=$1
source "$(dirname "$0")/lib.sh"
load_modules bochs
wait_for 5 test -c /dev/dri/card0 || { echo "no /dev/dri/card0 after loading bochs"; exit 1; }
mountpoint -q /sys/kernel/debug || mount -t debugfs none /sys/kernel/debug
state=/sys/kernel/debug/dri/0/state
[ -r "$state" ] || { echo "no DRM atomic state in debugfs ($state)"; exit 1; }
keep=$ARKIOSK_VM_RESULTS/display_kms
rm -rf "$keep"
mkdir -p "$keep"

# grab NAME: the virtual monitor's picture now, as KEEP/NAME.ppm.
grab() {
  : >"$ARKIOSK_VM_RESULTS/screendump/$1.request"
  if wait_for 30 test -f "$ARKIOSK_VM_RESULTS/screendump/$1.ppm"; then
    mv "$ARKIOSK_VM_RESULTS/screendump/$1.ppm" "$keep/$1.ppm"
  else
    fail "the host made no screendump '$1' within 30 s ($(cat "$ARKIOSK_VM_RESULTS/screendump/$1.failed" 2>/dev/null))"
  fi
}

console_fb=$(plane_fb) console_owner=$(fb_owner) console_mode=$(crtc_mode)
echo "the console: fb $console_fb by $console_owner, mode $console_mode"
[ "$console_owner" = "[fbcon]" ] || fail "the console's plane is not fbcon's ($console_owner)"
back_to_console() {  # after a run: the CRTC shows what it showed before
  local what=$1
  [ "$(plane_fb)" = "$console_fb" ] && [ "$(crtc_mode)" = "$console_mode" ] &&
    ok "$what: the console's framebuffer $console_fb and mode $console_mode are back" ||
    fail "$what: the plane shows fb $(plane_fb) by $(fb_owner) in mode $(crtc_mode), not the console's"
}

# A mode the connector does not have: refused, naming the modes it does have.
if "$arkiosk" render show --display kms --scene table --frames 1 --display-mode 1280x720 \
    >/tmp/refused.json 2>/tmp/refused.err; then
  fail "mode 1280x720, which Virtual-1 does not offer, was accepted"
else
  grep -q "mode 1280x720 not offered by Virtual-1; modes: 1280x800" /tmp/refused.err &&
    ok "mode 1280x720 refused: $(grep -o 'mode 1280x720 not offered.*' /tmp/refused.err | cut -c1-90)..." ||
    fail "the refusal does not name the connector and its modes: $(cat /tmp/refused.err)"
fi
back_to_console "after the refused mode"

# show NAME MODE WANT_MODE: render show on KMS until SIGTERM; grab the screen once
# arkiosk's buffers are on it.
show() {
  local name=$1 mode=$2 want=$3 pid status
  "$arkiosk" render show --display kms --scene table --frames 100000 --spin 0 --display-mode "$mode" \
    >"$keep/$name.json" 2>"$keep/$name.err" &
  pid=$!
  # The first frame takes 3-20 s under TCG while llvmpipe compiles its shaders.
  if wait_for 120 owned_by_arkiosk; then
    ok "$name: the plane scans out arkiosk's framebuffer $(plane_fb)"
    [ "$(crtc_mode)" = "$want" ] && ok "$name: the CRTC runs $want" ||
      fail "$name: the CRTC runs $(crtc_mode), not $want"
    sleep 1  # a few flips: the grab then shows a frame that followed others
    grab "$name"
  else
    fail "$name: arkiosk's framebuffer never reached the plane: $(tail -n 3 "$keep/$name.err")"
  fi
  kill -TERM "$pid" 2>/dev/null || true  # (gone already: its status says why)
  status=0
  wait "$pid" || status=$?
  [ "$status" -eq 0 ] && ok "$name: SIGTERM ended it with status 0" ||
    fail "$name: status $status after SIGTERM: $(tail -n 3 "$keep/$name.err")"
  local frames late
  frames=$(jq -r '.. | objects | .frames? // empty' "$keep/$name.json" 2>/dev/null | head -n 1 || true)
  late=$(jq -r '.. | objects | .late? // empty' "$keep/$name.json" 2>/dev/null | head -n 1 || true)
  [ -n "$frames" ] && [ "$frames" -ge 2 ] && ok "$name: $frames frames flipped, each commit's out-fence signalled ($late late)" ||
    fail "$name: the result reports no flipped frames: $(head -c 300 "$keep/$name.json")"
  back_to_console "$name, after SIGTERM"
}
show show_auto auto 1280x800

# The appliance itself: `arkiosk run --display kms` with a picture for its camera and
# no tracker or buttons (the status band says so, the same on every frame), in a mode
# that is not the preferred one.
"$arkiosk" render frame --scene wall --mode none --out "$keep/camera.png" >/dev/null 2>&1 ||
  fail "could not render the camera's picture"
mkdir -p /tmp/state
cat >"$keep/run.toml" <<TOML
[state]
dir = "/tmp/state"
[camera]
source = "file"
file = "$keep/camera.png"
width = 1280
height = 720
[display]
backend = "kms"
mode = "1024x768"
[world]
scene = "table"
TOML
"$arkiosk" --config "$keep/run.toml" --events /tmp/run-events.jsonl run >"$keep/run.json" 2>"$keep/run.err" &
run_pid=$!
if wait_for 120 owned_by_arkiosk && wait_for 60 grep -q '"type":"frame_presented"' /tmp/run-events.jsonl; then
  [ "$(crtc_mode)" = 1024x768 ] && ok "run: the appliance's frames are on the plane, mode 1024x768 as configured" ||
    fail "run: the CRTC runs $(crtc_mode), not the configured 1024x768"
  sleep 1
  grab run
else
  fail "run: the appliance's frames never reached the screen: $(tail -n 3 "$keep/run.err")"
fi
kill -TERM "$run_pid" 2>/dev/null || true
status=0
wait "$run_pid" || status=$?
[ "$status" -eq 0 ] && ok "run: SIGTERM ended it with status 0" || fail "run: status $status after SIGTERM"
back_to_console "run, after SIGTERM"
finish
