# Shared by the scenarios: runs `arkiosk demo --scene SCENE --headless --out DIR` (the
# real appliance against the emulated devices) and leaves its JSON in $out, its log in
# $err. Source it after tests/lib/cli_assert.sh. usage: play_scene ARKIOSK SCENE DIR
play_scene() {
  rm -rf "$3"
  mkdir -p "$3"
  run 0 "the appliance plays the $2 scene on the emulated devices" -- "$1" demo --scene "$2" --headless --out "$3"
  cp "$out" "$3/demo.json"
}
