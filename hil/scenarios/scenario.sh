# Shared by the scenarios: runs `arkiosk demo --scene SCENE --headless --out DIR` (the
# real appliance against the emulated devices) and leaves its JSON in $out, its log in
# $err. Source it after tests/lib/cli_assert.sh.
# usage: play_scene ARKIOSK SCENE DIR [more demo options]
play_scene() {
  rm -rf "$3"
  mkdir -p "$3"
  run 0 "the appliance plays the $2 scene on the emulated devices" -- "$1" demo --scene "$2" --headless --out "$3" "${@:4}"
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
