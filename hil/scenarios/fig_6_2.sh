#!/usr/bin/env bash
# Fig. 6.2 end to end: in the real appliance, the emulated buttons (5 ms of contact
# bounce) open the menu, go down to "Drop objects" and press OK. The block, the ball and
# the bottle must come to rest on the real table: the truth is the table scene's
# geometry, its top at z = 0.75 m. Each rests on three contacts, every contact on the
# top within 2 mm, and the ball (a 0.07 m sphere) with its centre 0.07 m above it.
# usage: fig_6_2.sh ARKIOSK ARTIFACTS_DIR
set -u
source "$(dirname "$0")/../../tests/lib/cli_assert.sh"
source "$(dirname "$0")/scenario.sh"
play_scene "$1" table "$2"
event_true "$2/events.jsonl" "len(of('menu_command', command='drop objects', scene='table')) == 1 and len(of('drop_at_rest', scene='table')) == 1" \
  "the buttons reached Drop objects through the real libgpiod, once, and the drop came to rest"
json_true "$out" "'fig-6.2' in j['figures']" "the figure was taken once they had come to rest"
python3 - "$out" <<'PY' >"$2/check.json"
import json, sys
run = json.load(open(sys.argv[1]))["runs"]["table"]
drops = {k: v for d in run["drops"] for k, v in d.items()}
out = {}
for name in ("block", "ball", "bottle"):
    d = drops[name]
    out[name] = {"stop": d["stop"], "contacts": len(d["contacts"]),
                 "worst_contact_mm": max(abs(c["world"][2] - 0.75) for c in d["contacts"]) * 1e3,
                 "z_m": run["objects"][name]["pose_in_world"]["translation_m"][2]}
print(json.dumps(out))
PY
cat "$2/check.json"
json_true "$2/check.json" "all(j[o]['stop'] == 'resting' and j[o]['contacts'] == 3 for o in j)" \
  "each came to rest on three contacts"
json_true "$2/check.json" "all(j[o]['worst_contact_mm'] < 2.0 for o in j)" "every contact on the table top (z = 0.75 m) within 2 mm"
json_true "$2/check.json" "abs(j['ball']['z_m'] - 0.82) < 0.0025" "the ball's centre one radius above the top"
finish
