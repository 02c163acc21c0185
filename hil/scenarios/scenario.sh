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
