#!/usr/bin/env bash
# Fig. 6.1 end to end: in the real appliance, the emulated pointer grabs the virtual lamp
# by its pole and carries it 0.6 m toward the real wall. The truth is the wall scene's
# geometry: the wall's front face is at y = 1.55 m, and the lamp's shade (a sphere of
# 0.18 m on its pole) reaches 0.18 m ahead of the lamp's origin. The wall must stop it
# after the lamp moved at least 0.3 m, with the shade at the face: no more past it than
# the collision tolerance allows (2 mm of camera Z, 2.05 mm along the wall's normal at
# the camera's 12 degree tilt) plus the rendered depth map's own error (0.5 mm), and no
# more than 6 mm short of it (the sphere's facets, the bisection's last step).
# usage: fig_6_1.sh ARKIOSK ARTIFACTS_DIR
set -u
source "$(dirname "$0")/../../tests/lib/cli_assert.sh"
source "$(dirname "$0")/scenario.sh"
play_scene "$1" wall "$2"
json_true "$out" "'fig-6.1' in j['figures']" "the figure was taken when the wall first stopped the lamp"
python3 - "$out" <<'PY' >"$2/check.json"
import json, sys
run = json.load(open(sys.argv[1]))["runs"]["wall"]
lamp = run["objects"]["lamp"]
y = lamp["pose_in_world"]["translation_m"][1]
print(json.dumps({"pointer": lamp["pointer"], "lamp_y_m": y, "moved_m": y - 1.0,
                  "shade_front_y_m": y + 0.18, "past_the_face_mm": 1e3 * (y + 0.18 - 1.55)}))
PY
cat "$2/check.json"
json_true "$2/check.json" "j['pointer'] and j['moved_m'] > 0.3" "the pointer carried the lamp more than 0.3 m"
json_true "$2/check.json" "-6.0 < j['past_the_face_mm'] < 2.55" \
  "it stopped at the wall's face: not short of it, and not past it by more than the tolerance"
finish
