#!/usr/bin/env bash
# The calibration and registration verbs as a user runs them, on real data (Debian's
# chessboard images, the pivot recordings) and on synthetic files with known truth
# (tests/app/data/calib/make_inputs.py states it). Checks answers, exit codes, messages,
# --json, and that --save stores only results that pass their quality gate.
# usage: calibration_cli_test.sh ARKIOSK DATA_DIR PIVOT_DIR
set -u
arkiosk=$1
data=$2/calib
pivot=$3
images=/usr/share/doc/opencv-doc/examples/data
source "$(dirname "$0")/../lib/cli_assert.sh"
state=$(mktemp -d)
trap 'rm -rf "$out" "$err" "$state"' EXIT

for verb in "calibrate camera" "calibrate pointer" "register points" "register image" "register tracker"; do
  run 0 "$verb --help" -- "$arkiosk" $verb --help
  help_true "$out" "'--json' in s['Options']" "$verb --help lists --json"
done

# Camera, planar path, on the real images.
run 0 "calibrate camera on opencv-doc's left*.jpg" -- "$arkiosk" calibrate camera \
  --images "$images/left*.jpg" --board 9x6 --square 0.025 --json --save --state-dir "$state"
json_true "$out" "abs(j['intrinsics']['fx'] - 536.07) < 1 and abs(j['intrinsics']['cx'] - 342.37) < 1" \
  "fx and cx match OpenCV's on these images"
json_true "$out" "j['intrinsics']['fv'] == j['intrinsics']['fx'] and j['intrinsics']['r0'] == j['intrinsics']['cy']" \
  "the paper's r0, c0, fu, fv are there"
json_true "$out" "[v['name'] for v in j['views'] if v['outlier']] == ['left02.jpg'] and j['saved']" \
  "left02 is the outlier view, and the result was saved"
says "$err" "[2/14] left01.jpg: 54 corners" "progress names each image"
says "$err" "[1/14] left.jpg: no target found, skipped" "an image without the board is skipped, not fatal"
says "$err" "outlier view: left02.jpg has an RMS of 1.220 px, over 3x the median view's 0.194 px; retake it or leave it out" \
  "the outlier is a warning on stderr"
cp "$state/camera.json" "$state/camera.before"

run 0 "calibrate camera --fix-aspect" -- "$arkiosk" calibrate camera \
  --images "$images/left0*.jpg" --board 9x6 --square 0.025 --fix-aspect --json
json_true "$out" "j['intrinsics']['fx'] == j['intrinsics']['fy']" "fx = fy"
run 1 "no image matches the glob" -- "$arkiosk" calibrate camera --images "$state/*.png"
says "$err" "no images match '$state/*.png'" "and says so"
run 1 "a wrong board size finds the target nowhere" -- "$arkiosk" calibrate camera \
  --images "$images/left0*.jpg" --board 7x4 --save --state-dir "$state"
says "$err" "the target was found in none of the images matching '$images/left0*.jpg'" "and says so"
run 1 "a malformed board size is refused" -- "$arkiosk" calibrate camera --images x --board 9by6
says "$err" "board size '9by6' must be COLUMNSxROWS, each 2 or more, like 9x6" "naming the bad size"
run 1 "--images and --points together are refused" -- "$arkiosk" calibrate camera --images x --points y
says "$err" "give either --images GLOB (a planar target in several views) or --points FILE (one view of known 3-D points)" \
  "naming the two paths"

# Camera, the paper's single view: fx 812, fy 790, cx 331.5, cy 247.25.
run 0 "calibrate camera --points on the synthetic rig" -- "$arkiosk" calibrate camera \
  --points "$data/rig_points.txt" --size 640x480 --json
json_true "$out" "abs(j['intrinsics']['fx'] / 812 - 1) < 0.01 and abs(j['intrinsics']['fy'] / 790 - 1) < 0.01" \
  "recovers the focal lengths"
json_true "$out" "abs(j['intrinsics']['cx'] - 331.5) < 3 and abs(j['intrinsics']['cy'] - 247.25) < 3" \
  "recovers the principal point"
json_true "$out" "'camera_pose_in_world' in j and j['stddev']['fx'] > 0" "with the camera's pose and deviations"
run 1 "coplanar points are refused" -- "$arkiosk" calibrate camera --points "$data/coplanar_points.txt" --save --state-dir "$state"
says "$err" "the calibration points are coplanar (their thickness is 0 % of their extent): the single-view DLT needs points off one plane; use the planar target path (--images) for a flat target" \
  "and the message says why"
run 1 "swapped picks fail the RMS gate" -- "$arkiosk" calibrate camera --points "$data/rig_points_mismatched.txt" \
  --size 640x480 --json --save --state-dir "$state"
says "$err" "error too high: RMS 17.386 px exceeds 1.000 px; check the picked points and the target's dimensions" \
  "the verdict says why"
says "$err" "not saved: the stored camera calibration is left as it was" "and nothing is replaced"
json_true "$out" "j['verdict'] == 'error too high' and not j['saved']" "the JSON says so too"
cmp -s "$state/camera.json" "$state/camera.before" && echo "ok: failed runs left the stored camera alone" || {
  echo "FAIL: a failed run changed the stored camera"; failures=$((failures + 1)); }

run 0 "an HD image size is accepted" -- "$arkiosk" calibrate camera --points "$data/rig_points.txt" --size 1920x1080
says "$err" "poor coverage of the image: points fall in 19 % of it; move the target into the corners and edges too" \
  "and the small rig in it is warned of"

# Bad input files: each names its problem.
printf '0 0 0 1 2\n0 0 1 3\n' >"$state/short.txt"
run 1 "a malformed line" -- "$arkiosk" calibrate camera --points "$state/short.txt"
says "$err" "$state/short.txt:2: expected 5 numbers (x y z row col), found 4" "names the file and line"
printf '0 0 nan 1 2\n' >"$state/nan.txt"
run 1 "a NaN" -- "$arkiosk" calibrate camera --points "$state/nan.txt"
says "$err" "$state/nan.txt:1: 'nan' is not a finite number" "is named"
run 1 "a missing file" -- "$arkiosk" calibrate camera --points "$state/absent.txt"
says "$err" "$state/absent.txt: cannot open: No such file or directory" "is named"
head -4 "$data/rig_points.txt" >"$state/few.txt"
run 1 "too few points" -- "$arkiosk" calibrate camera --points "$state/few.txt"
says "$err" "too few points: 3 given, the single-view calibration (DLT) needs at least 6 non-coplanar points" "are counted"

# Pointer: the real pivot recordings, reference tip (-17.7799, 1.1113, -156.8653) mm.
run 0 "calibrate pointer on the clean recording" -- "$arkiosk" calibrate pointer \
  --poses "$pivot/pivotCalibrationData.txt" --units mm --json --save --state-dir "$state"
json_true "$out" "max(abs(a * 1e3 - b) for a, b in zip(j['tip_in_receiver_m'], [-17.7799, 1.1113, -156.8653])) < 0.01" \
  "the tip matches the reference within 0.01 mm"
cp "$state/pointer.json" "$state/pointer.before"
run 1 "plain least squares fails its gate on the outlier recording" -- "$arkiosk" calibrate pointer \
  --poses "$pivot/pivotCalibrationDataWithOutliers.txt" --units mm --save --state-dir "$state"
says "$err" "error too high: RMS 33.59 mm (at most 2.00 mm); hold the tip still in the divot" "the verdict says why"
says "$err" "not saved: the stored pointer calibration is left as it was" "and nothing is replaced"
cmp -s "$state/pointer.json" "$state/pointer.before" && echo "ok: the stored pointer is unchanged" || {
  echo "FAIL: the stored pointer changed"; failures=$((failures + 1)); }
run 0 "--robust passes on the outlier recording" -- "$arkiosk" calibrate pointer \
  --poses "$pivot/pivotCalibrationDataWithOutliers.txt" --units mm --robust --json
json_true "$out" "max(abs(a * 1e3 - b) for a, b in zip(j['tip_in_receiver_m'], [-17.7799, 1.1113, -156.8653])) < 1" \
  "within 1 mm of the clean tip"
head -5 "$pivot/pivotCalibrationData.txt" >"$state/five.txt"
run 1 "five poses are too few" -- "$arkiosk" calibrate pointer --poses "$state/five.txt" --units mm
says "$err" "too few poses: 5 recorded, 10 needed" "says so"
run 1 "an unknown unit is refused" -- "$arkiosk" calibrate pointer --poses x --units cm
says "$err" "units 'cm' must be mm or m" "naming the bad unit"

# Tracker to world, with the stored pointer: 30 deg about z, (0.3, 0.1, -0.4) m.
run 0 "register tracker from four touches" -- "$arkiosk" register tracker \
  --poses "$data/touches.txt" --world "$data/world_landmarks.txt" --json --save --state-dir "$state"
json_true "$out" "abs(j['transform']['rotation_deg'] - 30) < 0.01 and max(abs(a - b) for a, b in zip(j['transform']['translation_m'], [0.3, 0.1, -0.4])) < 1e-4" \
  "recovers T_world_tracker"
test -f "$state/tracker_to_world.json" && echo "ok: tracker_to_world stored" || { echo "FAIL: not stored"; failures=$((failures + 1)); }
run 1 "register tracker without a pointer calibration" -- "$arkiosk" register tracker \
  --poses "$data/touches.txt" --world "$data/world_landmarks.txt" --state-dir "$state/empty"
says "$err" "registering the tracker needs the pointer's tip: run 'arkiosk calibrate pointer ... --save' first ($state/empty/pointer.json: no saved state)" \
  "says what to do first"

# The camera mount: the rig's view with its receiver tracked (10 deg about x, (0.02, -0.03, 0.05) m).
run 0 "calibrate camera --points with the receiver's pose gives the mount" -- "$arkiosk" calibrate camera \
  --points "$data/rig_points.txt" --size 640x480 --receiver-pose "$data/camera_receiver_pose.txt" \
  --json --save --state-dir "$state"
json_true "$out" "abs(j['camera_mount']['rotation_deg'] - 10) < 0.5 and max(abs(a - b) for a, b in zip(j['camera_mount']['translation_m'], [0.02, -0.03, 0.05])) < 0.01" \
  "recovers T_receiver_camera"
test -f "$state/camera_mount.json" && echo "ok: camera_mount stored" || { echo "FAIL: not stored"; failures=$((failures + 1)); }
run 1 "the mount without tracker_to_world" -- "$arkiosk" calibrate camera --points "$data/rig_points.txt" \
  --size 640x480 --receiver-pose "$data/camera_receiver_pose.txt" --state-dir "$state/empty"
says "$err" "the camera mount needs tracker_to_world: run 'arkiosk register tracker ... --save' first ($state/empty/tracker_to_world.json: no saved state)" \
  "says what to do first"

# Object registration from landmarks: 40 deg about (1,2,3), (0.5, -0.2, 0.8) m, 0.2 mm noise.
run 0 "register points" -- "$arkiosk" register points --model "$data/model.txt" \
  --world "$data/world.txt" --targets "$data/targets.txt" --json
json_true "$out" "abs(j['transform']['rotation_deg'] - 40) < 0.2 and j['fre_m'] < 0.0005 and len(j['targets']) == 2" \
  "recovers the pose, with FRE and two TREs"
# One touch 20 mm off (landmark 2): plain least squares fails the gate, --robust names it.
awk '!/^#/ && ++n == 2 {$1 += 0.02} {print}' "$data/world.txt" >"$state/world_one_off.txt"
run 1 "register points with one touch 20 mm off" -- "$arkiosk" register points --model "$data/model.txt" \
  --world "$state/world_one_off.txt"
says "$err" "error too high: FRE 6.686 mm exceeds 5.000 mm; landmark 2 is off by 14.228 mm (a wrong pairing or a bad touch?)" \
  "the plain fit fails the gate, naming the worst landmark"
run 0 "register points --robust with one touch 20 mm off" -- "$arkiosk" register points --model "$data/model.txt" \
  --world "$state/world_one_off.txt" --robust --json
json_true "$out" "j['outliers'] == [1] and j['max_left_out'] == 1 and j['fre_m'] < 0.0005 and abs(j['transform']['rotation_deg'] - 40) < 0.2" \
  "--robust leaves out landmark 2 alone and recovers the pose from the other five"
says "$err" "ok: FRE 0.266 mm over 5 of 6 landmarks (implied FLE 0.343 mm); left out landmark 2 (off by 19.8 mm): a wrong pairing or a bad touch" \
  "and says which, and by how much"
says "$err" "  landmark 2: 19.777 mm (left out)" "the residuals mark it"
run 1 "collinear landmarks are refused" -- "$arkiosk" register points --model "$data/collinear_model.txt" \
  --world "$data/collinear_model.txt"
says "$err" "the model landmarks are collinear (they spread 0 mm off their line): a rotation about that line is not determined; add a landmark off the line" \
  "and the message says so"
run 1 "mismatched landmark files are refused" -- "$arkiosk" register points --model "$data/model.txt" \
  --world "$data/world_landmarks.txt"
says "$err" "mismatched landmarks: the model has 6 and the world 4; each model landmark needs its measured world point, in the same order" \
  "naming both counts"

# Object registration from clicked pixels: 25 deg, (-0.05, 0.02, 0.7) m in the camera.
run 0 "register image" -- "$arkiosk" register image --model "$data/model.txt" \
  --pixels "$data/pixels.txt" --intrinsics "$data/intrinsics.json" --json
json_true "$out" "abs(j['candidates'][0]['transform']['rotation_deg'] - 25) < 1 and abs(j['candidates'][0]['transform']['translation_m'][2] - 0.7) < 0.01" \
  "recovers the model's pose in the camera"
run 1 "register image with a clicked pixel missing" -- "$arkiosk" register image --model "$data/model.txt" \
  --pixels "$data/targets.txt" --intrinsics "$data/intrinsics.json"
says "$err" "$data/targets.txt:2: expected 2 numbers (row col), found 3" "names the line"

finish
