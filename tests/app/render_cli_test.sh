#!/usr/bin/env bash
# `arkiosk render frame|depth` as a user runs them, on tests/app/data/render/scene.json.
# Depth-based occlusion from the real box's artificial depth map (rendered, read back,
# written as .png in mm and .akd in metres, read again) must hide exactly what
# model-based occlusion of the same box hides.
# usage: render_cli_test.sh ARKIOSK DATA_DIR [window] [kms]   (the display backends built)
set -u
arkiosk=$1
data=$2/render
with_window=${3:-}
with_kms=${4:-}
source "$(dirname "$0")/../lib/cli_assert.sh"
lib="$(cd "$(dirname "$0")/../lib" && pwd)"
src=$(cd "$(dirname "$0")/../.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$out" "$err" "$work"' EXIT

run 0 "render frame --help" -- "$arkiosk" render frame --help
help_true "$out" "'--mode' in s['Options']" "lists --mode"
run 0 "render frame, model-based, luma key" -- "$arkiosk" render frame --scene "$data/scene.json" \
  --mode model --output luma --out "$work/model.png"
# The GL renderer's name is the driver's, not arkiosk's ("llvmpipe (LLVM 15.0.6, 256 bits)"
# here; it differs by machine): read it from this frame's line, then match every frame's
# line whole with it.
line=$(grep -F ' 320x240 frame, output luma, model occlusion (hard edges), on ' "$err")
renderer=${line#* on }; renderer=${renderer%: "$work/model.png"}
says "$err" "320x240 frame, output luma, model occlusion (hard edges), on $renderer: $work/model.png" \
  "says what it drew, on which renderer, into which file"
run 0 "render frame, depth-based from the artificial depth map" -- "$arkiosk" render frame \
  --scene "$data/scene.json" --mode depth --output luma --out "$work/depth.png"
says "$err" "the scene has no depth map: using the real objects' artificial one (paper, 4.2)" "says where the depth came from"
cmp -s "$work/model.png" "$work/depth.png" && echo "ok: both occlusion modes give the same frame" || {
  echo "FAIL: model- and depth-based frames differ"; failures=$((failures + 1)); }

for format in akd png; do
  run 0 "render depth to .$format" -- "$arkiosk" render depth --scene "$data/scene.json" --out "$work/real.$format"
  sed "s|\"clip\"|\"depth_map\": \"$work/real.$format\", \"clip\"|" "$data/scene.json" >"$work/with-depth.json"
  cp "$data/tetra.obj" "$work/"
  run 0 "render frame with the .$format depth map" -- "$arkiosk" render frame --scene "$work/with-depth.json" \
    --mode depth --output luma --out "$work/from-$format.png"
  cmp -s "$work/model.png" "$work/from-$format.png" && echo "ok: the .$format depth map hides what the model hides" || {
    echo "FAIL: the frame from the .$format depth map differs"; failures=$((failures + 1)); }
done
test "$(stat -c %s "$work/real.akd")" -eq $((16 + 4 * 320 * 240)) && echo "ok: .akd is header + float32 per pixel" || {
  echo "FAIL: .akd size"; failures=$((failures + 1)); }

rm -f "$work/tetra.obj"
run 1 "a scene whose OBJ is missing is refused" -- "$arkiosk" render frame --scene "$work/with-depth.json" \
  --out "$work/x.png"
# After the OBJ's path is tinyobjloader's own message.
says "$err" "$work/with-depth.json: virtual[1].mesh.obj: $work/tetra.obj: Cannot open file [$work/tetra.obj]" "naming the file"
printf '{"arkiosk_scene": 2}' >"$work/v2.json"
run 1 "a newer scene version is refused" -- "$arkiosk" render frame --scene "$work/v2.json" --out "$work/x.png"
says "$err" "$work/v2.json: scene version 2 is not supported; this build reads version 1" "naming the version"
run 2 "an unknown mode is a usage error" -- "$arkiosk" render frame --scene "$data/scene.json" --mode fancy --out "$work/x.png"
says "$err" "--mode: 'fancy' is not one of model, depth or none" "naming the choices"
run 2 "an unknown edge mode is a usage error" -- "$arkiosk" render frame --scene "$data/scene.json" --edges fuzzy --out "$work/x.png"
says "$err" "--edges: 'fuzzy' is not one of hard or soft" "naming the choices"

# Output modes, edges and overlays; the configuration gives the defaults, flags override.
run 0 "render frame, depth view" -- "$arkiosk" render frame --scene "$data/scene.json" --output depth --out "$work/dv.png"
says "$err" "320x240 frame, output depth, model occlusion (hard edges), on $renderer: $work/dv.png" "says it is the depth view"
run 0 "render frame, soft edges, wireframe and bounds" -- "$arkiosk" render frame --scene "$data/scene.json" \
  --edges soft --wireframe --bounds --out "$work/soft.png"
says "$err" "320x240 frame, output composite, model occlusion (soft edges), on $renderer: $work/soft.png" "says the edges are soft"
printf '[render]\noutput = "luma"\n' >"$work/luma.toml"
run 0 "render.output from the configuration" -- "$arkiosk" --config "$work/luma.toml" render frame \
  --scene "$data/scene.json" --out "$work/config-luma.png"
cmp -s "$work/model.png" "$work/config-luma.png" && echo "ok: render.output = luma gives the luma-key frame" || {
  echo "FAIL: the configured luma frame differs from --output luma"; failures=$((failures + 1)); }
python3 - "$work" "$lib" <<'PY' && echo "ok: the depth view, wireframe and bounds show in the pictures" || { echo "FAIL: pictures"; failures=$((failures + 1)); }
import sys
sys.path.insert(0, sys.argv[2])
from png_rows import rows
work = sys.argv[1]
grey = [p for r in rows(work + '/dv.png') for p in r if p[0] and p[0] == p[1] == p[2]]
assert len(grey) > 1000, len(grey)  # surfaces in grey
soft = rows(work + '/soft.png')
green = sum(1 for r in soft for p in r if p[1] > 200 and p[0] < 100)
yellow = sum(1 for r in soft for p in r if p[0] > 200 and p[1] > 180 and p[2] < 80)
assert green > 100 and yellow > 100, (green, yellow)
PY

# render show: the same frames on a display.
run 0 "render show headless: PNG frames and a lossless video" -- "$arkiosk" render show --scene "$data/scene.json" \
  --display headless --frames 12 --spin 4 --frames-out "$work/show/f-%04d.png" --video "$work/show/v.mkv"
json_true "$out" "j['frames'] == 12 and j['frame_ms_median'] > 0 and 'headless' in j['display']" "reports 12 frames"
test "$(ls "$work/show"/f-*.png | wc -l)" -eq 12 && test -s "$work/show/v.mkv" && echo "ok: 12 PNGs and a video" || {
  echo "FAIL: show's files"; failures=$((failures + 1)); }
run 1 "render show on KMS without /dev/dri fails clearly" -- "$arkiosk" render show --scene "$data/scene.json" \
  --display kms --device /dev/dri/card9 --frames 1
if [ -n "$with_kms" ]; then says "$err" "cannot open DRM device /dev/dri/card9: No such file or directory" "naming the device"
else says "$err" "the KMS display: arkiosk was built without KMS support (configure with -DARKIOSK_WITH_KMS=ON and libgbm-dev, libdrm-dev)" \
  "saying the build lacks it"; fi
run 1 "render show in a window without a display fails clearly" -- env -u DISPLAY -u WAYLAND_DISPLAY \
  "$arkiosk" render show --scene "$data/scene.json" --display window --frames 1
if [ -n "$with_window" ]; then
  says "$err" "no X/Wayland display: set DISPLAY or run under xvfb-run" "saying what would work"
  run 0 "render show in a window under Xvfb" -- xvfb-run -a "$arkiosk" render show --scene "$data/scene.json" \
    --display window --frames 20 --spin 3
  json_true "$out" "j['frames'] == 20 and j['display'].startswith('window')" "presents 20 frames in the window"
else
  says "$err" "the window display: arkiosk was built without GLFW support (configure with -DARKIOSK_WITH_GLFW=ON and libglfw3-dev)" \
    "saying the build lacks it"
fi
run 2 "endless frames are for a window only" -- "$arkiosk" render show --scene "$data/scene.json" \
  --display headless --frames 0
says "$err" "--frames 0 (until the window closes) needs --display window; give a number of frames" "naming the option"
run 1 "a headless video of an unknown kind is refused" -- "$arkiosk" render show --scene "$data/scene.json" \
  --display headless --frames 1 --video "$work/v.webm"
says "$err" "video '$work/v.webm': unknown extension '.webm'; use .mp4 (mp4v), .mkv (FFV1) or .avi (MJPG)" "naming the file"

# The paper's scenes by name, at 1280x720: each written to the artifacts folder to look at.
artifacts=${ARKIOSK_ARTIFACTS:-$work/artifacts}
mkdir -p "$artifacts"
for scene in table doorway wall; do
  run 0 "render frame --scene $scene (composite with model-based occlusion)" -- "$arkiosk" render frame \
    --scene "$scene" --out "$artifacts/$scene.png"
  says "$err" "1280x720 frame, output composite, model occlusion (hard edges), on $renderer: $artifacts/$scene.png" "at 1280x720"
done
run 0 "render frame --scene doorway with depth-based occlusion" -- "$arkiosk" render frame --scene doorway \
  --mode depth --out "$artifacts/doorway-depth.png"
run 0 "render frame --scene table, the registration wireframe (Fig. 4.1)" -- "$arkiosk" render frame --scene table \
  --wireframe --out "$artifacts/table-wireframe.png"
python3 - "$artifacts" "$lib" <<'PY' && echo "ok: the scenes look like rooms (many colours, the virtual objects in them)" || { echo "FAIL: the scene pictures"; failures=$((failures + 1)); }
import sys
sys.path.insert(0, sys.argv[2])
from png_rows import rows
for name in ['table', 'doorway', 'wall', 'doorway-depth', 'table-wireframe']:
    picture = rows(f"{sys.argv[1]}/{name}.png")
    assert (len(picture[0]), len(picture)) == (1280, 720), name
    seen = {p for r in picture[::8] for p in r[::4]}
    assert len(seen) > 150, (name, len(seen))  # textured rooms, not flat colours (the table: 326)
PY
run 1 "an unknown scene name is refused" -- "$arkiosk" render frame --scene kitchen --out "$work/x.png"
# Where it looks: the installed scenes, then the build's ARKIOSK_SCENES_DIR (the sources' by default).
says "$err" "no scene 'kitchen': not a file, and not a scene name (table, doorway, wall, carry) in /usr/share/arkiosk/scenes, $src/hil/scenes" \
  "naming it and where it looked"

run 1 "a depth map in an unknown format is refused" -- "$arkiosk" render depth --scene "$data/scene.json" --out "$work/d.tiff"
says "$err" "$work/d.tiff: a depth map is written as .png (16-bit mm) or .akd (float32 m)" "naming the formats"

finish
