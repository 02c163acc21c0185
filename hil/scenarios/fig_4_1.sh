#!/usr/bin/env bash
# Fig. 4.1 end to end: the registration overlay. The appliance draws the registered real
# models' wireframe over the video; it must lie on the real table's (and floor's and
# wall's) edges as the scene's camera sees them: truth.py projects the boxes' edges.
# The wireframe is the pixels fig-4.1 adds to fig-5.1 (the same view, without it).
# usage: fig_4_1.sh ARKIOSK ARTIFACTS_DIR
set -u
source "$(dirname "$0")/../../tests/lib/cli_assert.sh"
source "$(dirname "$0")/scenario.sh"
here=$(dirname "$0")
play_scene "$1" table "$2" --output alpha
json_true "$out" "'fig-4.1' in j['figures'] and 'fig-5.1' in j['figures']" "the appliance took fig-4.1 and fig-5.1"
truth wireframe "$here/../scenes/table.json" "$2/fig-4.1.png" "$2/fig-5.1.png" \
  "$here/../trajectories/pivot-calibration.json" >"$2/check.json"
cat "$2/check.json"
json_true "$2/check.json" "j['edge_px'] > 5000 and j['line_px'] > 5000" "the view holds the table's edges and the overlay drew lines"
json_true "$2/check.json" "j['lines_on_an_edge'] > 0.99" "over 99 % of the wireframe lies within 2 px of a real edge"
json_true "$2/check.json" "j['edges_drawn'] > 0.98" "over 98 % of the real edges in view have the wireframe within 2 px"
finish
