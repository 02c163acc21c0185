#!/usr/bin/env bash
# On the host, after the VM's camera_uvc: what came through uvcvideo, libcamera and
# arkiosk's conversions against what the emulated webcam sent (camera_uvc_frames.py),
# and the run's keyed Fig. 5.1 against the table scene's truth, as the figure scenario
# (hil/scenarios/fig_5_1.sh) checks it.
# usage: camera_uvc_frames.sh RESULTS_DIR
set -u
dir=$1
here=$(cd "$(dirname "$0")" && pwd)
source "$here/../../../tests/lib/cli_assert.sh"
source "$here/../../scenarios/scenario.sh"
/usr/bin/python3 "$here/camera_uvc_frames.py" "$dir" >"$dir/frames.json" || { echo "FAIL: the frames could not be compared"; exit 1; }
cat "$dir/frames.json"
for case in yuyv-640x480 yuyv-1280x720 mjpeg-640x480 mjpeg-1280x720; do
  json_true "$dir/frames.json" "j['$case']['wire_within_2'] >= 0.999" \
    "$case: the grab is what the camera sent, decoded independently (99.9 % of pixels within 2 levels)"
  json_true "$dir/frames.json" "j['$case']['picture_within_8'] >= 0.97" \
    "$case: and the emulated world's picture it was made from (97 % within 8 levels; 4:2:0 chroma, JPEG)"
  json_true "$dir/frames.json" "j['$case']['shifted_within_2'] < 0.9" "$case: a grab one row off would fail"
done
truth occlusion "$here/../../scenes/table.json" "$dir/fig-5.1.png" "$here/../../trajectories/pivot-calibration.json" \
  >"$dir/check.json"
cat "$dir/check.json"
json_true "$dir/check.json" "j['truth_hidden_px'] > 5000" "the truth has virtual surface hidden by real surface (the figure shows occlusion)"
json_true "$dir/check.json" "j['iou'] > 0.998" "the visible virtual pixels match the truth (IoU > 0.998)"
json_true "$dir/check.json" "j['wrong_outside_band_px'] <= 20" \
  "at most 20 pixels disagree with the truth beyond its edge band (the edge pixels grown by 2 px)"
json_true "$dir/check.json" "j['shown_where_hidden_px'] <= 10" "no virtual surface shows where a real one hides it"
finish
