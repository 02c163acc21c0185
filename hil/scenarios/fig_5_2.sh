#!/usr/bin/env bash
# Fig. 5.2 end to end: depth-based occlusion. The appliance writes the real world's depth
# map into the depth buffer, and the doorway's right jamb hides the part of the virtual
# sofa that is through it. The keyed snapshot must match the doorway scene's cast from
# the demo's camera (front left of the doorway).
# usage: fig_5_2.sh ARKIOSK ARTIFACTS_DIR
set -u
source "$(dirname "$0")/../../tests/lib/cli_assert.sh"
source "$(dirname "$0")/scenario.sh"
source "$(dirname "$0")/occlusion.sh"
check_occlusion "$1" doorway fig-5.2 still-doorway.json "$2"
event_true "$2/events.jsonl" "[(x['occlusion'], x['output']) for x in of('started', command='run', scene='doorway')] == [('depth', 'alpha')]" \
  "the run used depth-based occlusion and the keyed output"
finish
