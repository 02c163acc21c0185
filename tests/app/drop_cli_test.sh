#!/usr/bin/env bash
# `arkiosk drop` as a user runs it on the table scene (paper, Fig. 6.2): the block
# dropped with the world's down as gravity rests on the tabletop (z = 0.75 m in the
# scene) with three contacts, by the depth map and by the registered models, and prints
# its resting pose, contacts, steps and time as JSON. Dropped past the floor's edge
# (the floor spans x in [-4, 4]) it stops for want of support; out of the camera's view,
# because the depth map cannot see it. Bad options are named.
# usage: drop_cli_test.sh ARKIOSK
set -u
arkiosk=$1
source "$(dirname "$0")/../lib/cli_assert.sh"
src=$(cd "$(dirname "$0")/../.." && pwd)
# outcome STOP REASON: the line drop logs for the block's drop whose JSON is in $out. Its
# counts and time come from that JSON (the time differs every run); STOP and REASON are
# what the test expects.
outcome() {
  python3 -c 'import json, sys
j = json.load(open(sys.argv[1]))
print("block: %s after %d steps (%d queries, %.1f ms): %s" % (sys.argv[2], j["steps"], j["queries"], j["seconds"] * 1e3, sys.argv[3]))' \
    "$out" "$1" "$2"
}

for world in depth model; do
  run 0 "drop the block on the table ($world world)" -- "$arkiosk" drop --scene table --object block \
    --world "$world" --gravity-world 0,0,-1 --turn 20,10,0 --at -0.4,0.5,1.1 --json
  json_true "$out" "j['stop'] == 'resting' and j['stable'] and len(j['contacts']) == 3" "rests on three contacts"
  json_true "$out" "all(abs(c['world'][2] - 0.75) < 0.002 for c in j['contacts'])" "every contact on the top, within 2 mm"
  json_true "$out" "abs(j['pose_in_world']['translation_m'][2] - 0.81) < 0.002" "its centre 6 cm (half the block) above the top"
  json_true "$out" "j['steps'] > 0 and j['seconds'] > 0 and j['queries'] >= j['steps']" "with its steps, queries and time"
  json_true "$out" "abs(j['gravity_world'][2] + 1) < 1e-9" "gravity carried to the world is straight down"
  says "$err" "$(outcome resting "resting on three contacts")" "and says so"
done

run 0 "drop the block past the floor's edge (model world)" -- "$arkiosk" drop --scene table --object block \
  --world model --gravity-world 0,0,-1 --at 5,1,1 --json
json_true "$out" "j['stop'] == 'no_support' and j['contacts'] == []" "stops: no support"
says "$err" "$(outcome no_support "no support: it lies beyond the lowest real surface along gravity, nothing can stop it")" \
  "saying why"
run 0 "drop the block out of the camera's view (depth world)" -- "$arkiosk" drop --scene table --object block \
  --at 5,1,1 --json
json_true "$out" "j['stop'] == 'out_of_view'" "stops: out of view"
says "$err" "$(outcome out_of_view "fell out of the camera's view: the world cannot see any of it")" "saying why"
run 0 "a step limit stops it too" -- "$arkiosk" drop --scene table --object block --max-steps 5 --json
json_true "$out" "j['stop'] == 'step_limit' and j['steps'] == 5" "after five steps"

work=$(mktemp -d)
trap 'rm -rf "$out" "$err" "$work"' EXIT
printf '[gravity]\nframe = "world"\nx = 0\ny = 0\nz = -1\n[physics]\ntolerance_m = 0.001\npoints = "bbox"\n' >"$work/down.toml"
run 0 "gravity, tolerance and points from the configuration" -- "$arkiosk" --config "$work/down.toml" drop \
  --scene table --object block --turn 20,10,0 --at -0.4,0.5,1.1 --json
json_true "$out" "abs(j['gravity_world'][2] + 1) < 1e-9 and j['tolerance_m'] == 0.001 and j['points'] == 'bounding box'" \
  "the world's down, 1 mm, the bounding box"
json_true "$out" "j['stop'] == 'resting' and abs(j['pose_in_world']['translation_m'][2] - 0.81) < 0.002" "and it rests on the top"
run 0 "--tolerance overrides it" -- "$arkiosk" --config "$work/down.toml" drop --scene table --object block \
  --tolerance 0.004 --json
json_true "$out" "j['tolerance_m'] == 0.004" "4 mm"
printf '[gravity]\ny = 0\n' >"$work/none.toml"
run 2 "a configured gravity of zero" -- "$arkiosk" --config "$work/none.toml" drop --scene table --object block
says "$err" "$work/none.toml: gravity.x, gravity.y and gravity.z are all 0: gravity needs a direction, such as 0, 1, 0 on the screen" \
  "is refused"

run 1 "an unknown object" -- "$arkiosk" drop --scene table --object teapot
says "$err" "table: no virtual object 'teapot' in the scene; it has 'chair 1', 'chair 2', 'block', 'ball', 'bottle'" \
  "is named, with those there are"
run 1 "an unknown scene" -- "$arkiosk" drop --scene nosuch --object block
# Where it looks: the installed scenes, then the build's ARKIOSK_SCENES_DIR (the sources' by default).
says "$err" "no scene 'nosuch': not a file, and not a scene name (table, doorway, wall, carry) in /usr/share/arkiosk/scenes, $src/hil/scenes" \
  "is named"
run 1 "zero gravity" -- "$arkiosk" drop --scene table --object block --gravity 0,0,0
says "$err" "--gravity must be a direction: not all zero, of a finite length" "is refused, naming the option"
run 1 "gravity of an infinite length" -- "$arkiosk" drop --scene table --object block --gravity-world 1e308,1e308,0
says "$err" "--gravity-world must be a direction: not all zero, of a finite length" "is refused, naming the option"
run 1 "a tolerance that is not a number" -- "$arkiosk" drop --scene table --object block --tolerance nan
says "$err" "--tolerance must be a finite number of metres from 0 to 1" "is refused"
for opt in "--points bbox" "--tolerance 0.01" "--depth-map x.png"; do
  run 1 "$opt with the model world" -- "$arkiosk" drop --scene table --object block --world model $opt
  says "$err" "${opt%% *} is for the depth world, not --world model" "is refused, not ignored"
done
run 2 "gravity with two numbers" -- "$arkiosk" drop --scene table --object block --gravity 1,2
run 2 "gravity given both ways" -- "$arkiosk" drop --scene table --object block --gravity 0,1,0 --gravity-world 0,0,-1
run 2 "an unknown point set" -- "$arkiosk" drop --scene table --object block --points octree
says "$err" "--points: 'octree' is not one of bbox, vertices or hierarchy" "names the choices"
run 2 "an unknown world" -- "$arkiosk" drop --scene table --object block --world octree
says "$err" "--world: 'octree' is not one of depth or model" "names the choices"
run 1 "a missing depth map" -- "$arkiosk" drop --scene table --object block --depth-map /nonexistent/depth.png
says "$err" "/nonexistent/depth.png: cannot open: No such file or directory" "names the file"
finish
