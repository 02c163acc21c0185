# Shared by the scenarios: runs `arkiosk demo --scene SCENE --headless --out DIR` (the
# real appliance against the emulated devices) and leaves its JSON in $out, its log in
# $err and its event stream in DIR/events.jsonl. Source it after tests/lib/cli_assert.sh.
# usage: play_scene ARKIOSK SCENE DIR [more demo options]
play_scene() {
  rm -rf "$3"
  mkdir -p "$3"
  run 0 "the appliance plays the $2 scene on the emulated devices" -- "$1" --events "$3/events.jsonl" demo --scene "$2" --headless --out "$3" "${@:4}"
  cp "$out" "$3/demo.json"
}

# The figures' truth (truth.py) needs Debian's numpy and PIL: /usr/bin/python3, not
# whatever python3 comes first on PATH.
truth() {
  /usr/bin/python3 "$(dirname "${BASH_SOURCE[0]}")/truth.py" "$@"
}

# The screen in PNG, read back by tesseract, matches the shell glob PATTERN.
# usage: screen_reads PNG PATTERN DESCRIPTION
screen_reads() {
  local text
  text=$(OMP_THREAD_LIMIT=1 tesseract "$1" stdout -l eng --psm 3 2>/dev/null | tr '\n' ' ')
  echo "screen $(basename "$1"): $text"
  # shellcheck disable=SC2053  # the pattern is a glob on purpose
  if [[ $text == $2 ]]; then echo "ok: $3"; else
    echo "FAIL: $3: the screen does not read '$2'"; failures=$((failures + 1)); fi
}

# The start of a scenario that runs `arkiosk run` itself: sets $arkiosk, $dir (emptied),
# $here (this folder) and $emulate (arkiosk-emulate: $ARKIOSK_EMULATE or on PATH).
# usage: begin_scenario ARKIOSK ARTIFACTS_DIR
begin_scenario() {
  arkiosk=$1 dir=$2
  here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
  emulate=${ARKIOSK_EMULATE:-arkiosk-emulate}
  rm -rf "$dir"
  mkdir -p "$dir"
}

# The summary SUMMARY (the JSON `arkiosk run` printed) says the buttons ran on the
# libgpiod that ctest names in ARKIOSK_BUTTONS_LIBRARY ("libgpiod 2.1.3": the version
# CMake's pkg-config found for this build), as the loaded library reports itself.
# usage: buttons_ran_on SUMMARY
buttons_ran_on() {
  if [ -z "${ARKIOSK_BUTTONS_LIBRARY:-}" ]; then
    echo "note: ARKIOSK_BUTTONS_LIBRARY is not set (ctest sets it), so the buttons' libgpiod is not checked"
    return
  fi
  json_true "$1" "j['buttons_library'] == '$ARKIOSK_BUTTONS_LIBRARY'" "the buttons ran on $ARKIOSK_BUTTONS_LIBRARY"
}

# The configuration of a scenario's `arkiosk run`: its state in DIR/state, the emulated
# camera at WIDTH x HEIGHT, the headless display with its video in DIR/run.mp4, and the
# world SCENE. Standard input follows the [world] table's scene line: more [world] keys,
# then tables of their own.
# usage: write_run_config FILE DIR SCENE WIDTH HEIGHT <<TOML ... TOML
write_run_config() {
  {
    printf '[state]\ndir = "%s/state"\n' "$2"
    printf '[camera]\nsource = "emulated"\nwidth = %s\nheight = %s\n' "$4" "$5"
    printf '[display]\nbackend = "headless"\nvideo = "%s/run.mp4"\n' "$2"
    printf '[world]\nscene = "%s"\n' "$3"
    cat
  } >"$1"
}

# The emulated buttons' script: each "BUTTON AT_S" held 80 ms with 5 ms of contact
# bounce, AT_S counted from when the process's button driver has opened its lines; with
# CLOCK=emulator in the environment, from the emulated devices' t = 0 instead (their
# trajectory's and camera script's: app/test_emulation.hpp), for presses that must land
# in a pose or a view of those scripts.
# "select:ITEM AT [EVERY]" goes Down from the top menu's first item to ITEM (its place
# from the menu model, field/field.hpp) and presses OK, EVERY seconds apart (0.5).
# usage: [CLOCK=emulator] write_presses FILE "ok 1.0" "select:pointer 1.6 0.6" ...
write_presses() {
  local file=$1 sep="" press button at every
  shift
  {
    echo "{\"clock\": \"${CLOCK:-open}\", \"presses\": ["
    for press in "$@"; do
      read -r button at every <<<"$press"
      case $button in
        select:*) echo "$sep  {\"select\": \"${button#select:}\", \"at_s\": $at, \"every_s\": ${every:-0.5}, \"hold_ms\": 80, \"bounce_ms\": 5}" ;;
        *) echo "$sep  {\"button\": \"$button\", \"at_s\": $at, \"hold_ms\": 80, \"bounce_ms\": 5}" ;;
      esac
      sep=","
    done
    echo ']}'
  } >"$file"
}

# The trajectory's t = 0 (CLOCK_MONOTONIC ns) from arkiosk-emulate's events (EVENTS, its
# --events), in $origin; a failure, and 0, if they hold none.
# usage: trajectory_origin EVENTS
trajectory_origin() {
  origin=$(event_value "$1" "of('started')[0]['trajectory_origin_ns']" 2>/dev/null)
  if [ -n "$origin" ]; then echo "ok: the emulator said its trajectory's origin"; else
    echo "FAIL: no trajectory origin from arkiosk-emulate"; failures=$((failures + 1)); origin=0; fi
}
