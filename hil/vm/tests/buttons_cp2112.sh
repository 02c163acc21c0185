#!/bin/bash
# In the VM: the field buttons through the kernel's gpiolib. arkiosk-usbip plugs in a
# CP2112 (USB-HID to GPIO bridge) with Up, Down, OK and Back on GPIO.0-3, switches to
# ground with pull-ups; the kernel's hid-cp2112 binds it and registers its gpiochip,
# which polls the levels about every 44 ms (the chip has no GPIO interrupt). The tracker
# is plugged in too, pivoting its pointer. The real `arkiosk run` reads the buttons
# through libgpiod and walks the pointer-calibration flow of its menu by them, each step
# once the screen shows the one before: open the menu, down to "Calibrate pointer",
# start, OK on the verdict; before that, Back held with the menu closed. Checked:
#   - the driver's probe and its gpiochip (8 lines, named in sysfs by the HID device);
#   - each press (120 ms, 5 ms of contact bounce at each end) is one press and one
#     release in the appliance, its kernel time stamp within 150 ms after the contact
#     closed (a poll period and the round trip) and never before;
#   - Back held 1.5 s gives one long press, due 1000 ms (buttons.long_press_ms) after
#     its press;
#   - a restart (the run killed with OK held, as by a power cut, and started again):
#     the stored calibration is in use, OK's release alone is taken for nothing, and a
#     press still comes through (hid-cp2112 polls again for the new consumer);
#   - the flow completes: the pivot solved, judged good, accepted and stored, its tip
#     within 1 mm of the trajectory's 150 mm, in a file that a kill straight after the
#     accept leaves whole.
# usage: buttons_cp2112.sh ARKIOSK ARKIOSK_USBIP TRAJECTORY
arkiosk=$1 USBIP=$2 trajectory=$3
source "$(dirname "$0")/lib.sh"
load_modules vhci_hcd usbhid hid_generic hid_cp2112
keep=$ARKIOSK_VM_RESULTS/buttons_cp2112
rm -rf "$keep" /tmp/state
mkdir -p "$keep" /tmp/state

start_buttons "$keep/buttons.jsonl"
if wait_for 20 cp2112_gpiochip >/dev/null; then
  chip=$(cp2112_gpiochip)
  ok "hid-cp2112 bound the CP2112: $chip"
else
  fail "no gpiochip from hid-cp2112 within 20 s: $(dmesg | grep -i cp2112 | tail -n 3)"
  finish
fi
dmesg >/tmp/dmesg.txt
grep -q 'Part Number: 0x0C Device Version: 0x03' /tmp/dmesg.txt && ok "the driver read the chip's version (part 0x0C)" ||
  fail "the driver did not report the chip's version: $(grep -i cp2112 /tmp/dmesg.txt | tail -n 3)"
# The chip's lines, from gpiolib's sysfs class entry whose device is the CP2112.
lines=""
for entry in /sys/class/gpio/gpiochip*; do
  case "$(readlink -f "$entry/device")" in */0003:10C4:EA90.*) lines=$(cat "$entry/ngpio") label=$(cat "$entry/label") ;; esac
done
[ "$lines" = 8 ] && ok "its gpiochip '$label' has 8 lines" || fail "the CP2112's gpiochip has '${lines}' lines, not 8"

start_usbip "$keep/tracker.jsonl" tracker --serial AKT-VM-BUTTONS-1 --trajectory "$trajectory"
{
  cat <<TOML
[state]
dir = "/tmp/state"
[camera]
source = "file"
file = "/tmp/no-camera-in-this-test.png"
width = 640
height = 360
[display]
backend = "headless"
[render]
# This checks the kernel's devices; shadows only slow the frames TCG draws (docs/models.md).
shadows = false
[world]
scene = "table"
[menu]
countdown_s = 1.0
TOML
  cp2112_buttons_table "$chip"
  printf 'debounce_ms = 20\nlong_press_ms = 1000\n'
} >"$keep/arkiosk.toml"
events=$keep/events.jsonl
start_run() {  # EVENTS: arkiosk run on the devices, its events in EVENTS
  events=$1
  "$arkiosk" --config "$keep/arkiosk.toml" --events "$events" run >"${events%.jsonl}.json" 2>"${events%.jsonl}.err" &
  run_pid=$!
  unplug_at_exit "$run_pid"
}
has_event() { grep -q "$1" "$events" 2>/dev/null; }
# The events written whole so far (the appliance may be writing the last line).
complete_events() { head -n "$(wc -l <"$events")" "$events"; }
count_events() { grep -c "$1" "$events" 2>/dev/null || true; }
# The last menu_screen event's screen and selected item.
screen_now() { grep '"type":"menu_screen"' "$events" 2>/dev/null | tail -n 1 | jq -r '.screen + " " + ((if .selected >= 0 then (.items // [])[.selected] else null end) // "")' || true; }
screen_is() { [[ "$(screen_now)" == $1 ]]; }
press() { buttons_say "press $1 120 5"; }
step() {  # BUTTON WAIT_PATTERN WHAT: press, then wait for the screen
  press "$1" || return 1
  wait_for 60 screen_is "$2" || { fail "after $1: the screen is '$(screen_now)', not '$2' ($3)"; return 1; }
  ok "$1: $3 ($(screen_now))"
}
up_and_drawing() {  # the appliance has both devices and has drawn a frame
  if ! wait_for 240 has_event '"type":"device_connected".*"device":"buttons"' ||
     ! wait_for 60 has_event '"type":"device_connected".*"device":"tracker"' ||
     ! wait_for 120 has_event '"type":"frame_presented"'; then
    fail "$1: the appliance did not come up with the buttons and the tracker: $(tail -n 3 "${events%.jsonl}.err")"
    return 1
  fi
  ok "$1: the appliance has the buttons on $chip and the tracker, and draws"
}

start_run "$keep/events.jsonl"
up_and_drawing "first run" || finish
# Back held 1.5 s with the menu closed: press, long press and release, and nothing shown.
buttons_say "press back 1500 5"
wait_for 60 has_event '"action":"long_press"' || fail "no long press from Back held 1.5 s"
wait_for 30 has_event '"action":"release".*"button":"back"' || fail "no release of Back"
flow_ok=1
step ok 'top*' "the menu opens" &&
  step down 'top Calibrate pointer' "down to Calibrate pointer" &&
  step ok 'pointer*' "the pointer flow starts" || flow_ok=0
if [ "$flow_ok" = 1 ]; then
  if wait_for 120 screen_is 'verdict*'; then
    ok "the pivot was collected and solved: the verdict is on the screen"
    sleep 1  # the verdict screen ignores OK for its first 250 ms (a press meant for the step before)
    press ok && wait_for 60 has_event '"type":"calibration_accepted"' && ok "OK accepts the verdict" ||
      { fail "OK on the verdict: no calibration_accepted (the screen: $(screen_now))"; flow_ok=0; }
  else
    fail "no verdict within 120 s (the screen: $(screen_now))"
    flow_ok=0
  fi
fi
# Every press made so far has reached the appliance, release and all (the menu acts on
# the press, so an accept can come before its release is read).
presses_made() { [ "$(grep -c '"event":"press"' "$keep/buttons.jsonl" || true)" -ge "$1" ]; }
releases_seen() { [ "$(count_events '"type":"button","action":"release"')" -ge "$1" ]; }
wait_for 10 presses_made 5 || fail "arkiosk-usbip reported $(grep -c '"event":"press"' "$keep/buttons.jsonl") of the 5 presses"
# The appliance writes a button's event from its main loop, which is busy 20-30 s after
# the accept (under TCG) starting the pointer's manipulation.
wait_for 90 releases_seen 5 ||
  fail "the appliance has $(count_events '"type":"button","action":"release"') releases for the 5 presses made"

# A power cut with OK held: the run is killed at once (what was stored must hold, and
# its start of manipulation, 20-30 s under TCG, is not waited for); the second run
# comes up with OK still held and must take its release alone for nothing. Then a
# press must still come through: hid-cp2112 polls again for the new consumer.
buttons_say "hold ok"
sleep 0.3
kill -KILL "$run_pid" 2>/dev/null || true
wait "$run_pid" 2>/dev/null || true
start_run "$keep/events-2.jsonl"
if up_and_drawing "after the restart"; then
  complete_events | grep -m 1 '"type":"calibration_in_use"' | jq -e '.pointer_tip_mm != null' >/dev/null &&
    ok "after the restart: the pointer calibration stored before the kill is in use" ||
    fail "after the restart the stored pointer calibration is not in use: $(grep calibration_in_use "$events" | head -c 300)"
  buttons_say "release ok"
  wait_for 60 has_event '"type":"button".*"button":"ok"' || fail "after the restart: OK's release did not reach the appliance"
  sleep 1
  seen=$(complete_events | grep '"type":"button"' | jq -c '[.button, .action]' | tr -d '\n' || true)
  [ "$seen" = '["ok","release"]' ] && [[ "$(screen_now)" == closed* ]] &&
    ok "OK held through the restart: only its release, the menu still closed" ||
    fail "OK held through the restart gave $seen, the screen '$(screen_now)'"
  step ok 'top*' "after the restart a press still comes through the driver's polling: the menu opens" || true
  wait_for 30 releases_seen 2 || fail "after the restart: the press's release did not reach the appliance"
fi
kill -KILL "$run_pid" 2>/dev/null || true
wait "$run_pid" 2>/dev/null || true
stop_buttons || fail "arkiosk-usbip buttons did not stop cleanly"
stop_usbip || fail "arkiosk-usbip tracker did not stop cleanly"

# The presses the emulator made against the button events the appliance decided.
jq -c 'select(.event == "press")' "$keep/buttons.jsonl" >/tmp/made.jsonl
cat "$keep/events.jsonl" "$keep/events-2.jsonl" 2>/dev/null | jq -c 'select(.type == "button")' >/tmp/seen.jsonl
made=$(grep -c . /tmp/made.jsonl || true)
echo "presses made: $made; button events seen: $(grep -c . /tmp/seen.jsonl || true)"
jq -s --slurpfile seen /tmp/seen.jsonl '
  [ .[] as $p
    | ($seen | map(select(.button == $p.button and .at_ns >= $p.down_ns - 1000000 and .at_ns < $p.up_ns + 300000000))) as $mine
    | { button: $p.button,
        hold_ms: (($p.up_ns - $p.down_ns) / 1e6),
        presses: ($mine | map(select(.action == "press")) | length),
        releases: ($mine | map(select(.action == "release")) | length),
        long_presses: ($mine | map(select(.action == "long_press")) | length),
        press_latency_ms: ((($mine | map(select(.action == "press")) | .[0].at_ns // 0) - $p.down_ns) / 1e6),
        release_latency_ms: ((($mine | map(select(.action == "release")) | .[0].at_ns // 0) - $p.up_ns) / 1e6),
        long_after_press_ms: ((($mine | map(select(.action == "long_press")) | .[0].at_ns // 0)
                               - ($mine | map(select(.action == "press")) | .[0].at_ns // 0)) / 1e6) } ]' \
  /tmp/made.jsonl >"$keep/presses.json"
jq -c '.[]' "$keep/presses.json"
[ "$made" -ge 6 ] || fail "only $made presses were made"
jq -e 'all(.[]; .presses == 1 and .releases == 1)' "$keep/presses.json" >/dev/null &&
  ok "each press, bounce and all, is one press and one release in the appliance" ||
  fail "a press was lost or doubled through the kernel's polling"
jq -e 'all(.[]; .press_latency_ms >= 0 and .press_latency_ms <= 150 and .release_latency_ms >= 0 and .release_latency_ms <= 150)' \
  "$keep/presses.json" >/dev/null &&
  ok "each edge's kernel time stamp is 0-150 ms after the contact moved (max press $(jq '[.[].press_latency_ms] | max | floor' "$keep/presses.json") ms, release $(jq '[.[].release_latency_ms] | max | floor' "$keep/presses.json") ms)" ||
  fail "an edge's time stamp is outside 0-150 ms after the contact moved"
jq -e '[.[] | select(.hold_ms > 1000)] | length == 1 and (.[0].long_presses == 1) and (.[0].long_after_press_ms | . >= 999 and . <= 1001)' \
  "$keep/presses.json" >/dev/null &&
  ok "Back held 1.5 s: one long press, due 1000 ms after its press" ||
  fail "the long press is missing, doubled or mistimed"
[ "$(jq -r 'select(.event == "stopped") | .refused' "$keep/buttons.jsonl")" = 0 ] &&
  ok "the driver asked the CP2112 nothing it refused (polled every $(jq -r 'select(.event == "stopped") | .poll_interval_ms_median' "$keep/buttons.jsonl") ms, median)" ||
  fail "the CP2112 refused $(jq -r 'select(.event == "stopped") | .refused' "$keep/buttons.jsonl") requests"

events=$keep/events.jsonl  # the first run's
if [ "$flow_ok" = 1 ]; then
  jq -s -e '[.[] | select(.type == "calibration_result" and .flow == "pointer") | .verdict] == ["good"]' "$events" >/dev/null &&
    ok "the pointer was solved once and judged good" || fail "the pointer's verdict: $(jq -c 'select(.type == "calibration_result")' "$events")"
  jq -s -e '[.[] | select(.type == "calibration_accepted" and .flow == "pointer")] | length == 1' "$events" >/dev/null &&
    ok "the calibration was accepted" || fail "no calibration_accepted for the pointer"
  if [ -f /tmp/state/pointer.json ]; then
    error_mm=$(jq '.data.tip_in_receiver_m as $t | (($t[0]*$t[0]) + ($t[1]*$t[1]) + (($t[2]-0.15)*($t[2]-0.15))) | sqrt * 1000' /tmp/state/pointer.json)
    cp /tmp/state/pointer.json "$keep/"
    awk -v e="$error_mm" 'BEGIN { exit !(e < 1.0) }' && ok "the stored tip is $error_mm mm from the trajectory's (bound 1 mm)" ||
      fail "the stored tip is $error_mm mm from the trajectory's (bound 1 mm)"
  else
    fail "no pointer.json was stored"
  fi
fi
finish
