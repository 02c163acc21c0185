#!/usr/bin/env bash
# Fig. 5.1 end to end: model-based occlusion. In the real appliance, the registered model
# of the real table hides the parts of the virtual chairs behind it. The keyed snapshot
# must match the table scene's cast: every pixel where a chair (or a floating object)
# is nearer than the real world shows it, every other pixel is clear.
# usage: fig_5_1.sh ARKIOSK ARTIFACTS_DIR
set -u
source "$(dirname "$0")/../../tests/lib/cli_assert.sh"
source "$(dirname "$0")/scenario.sh"
source "$(dirname "$0")/occlusion.sh"
check_occlusion "$1" table fig-5.1 pivot-calibration.json "$2"
finish
