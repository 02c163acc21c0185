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
work=$(mktemp -d)
trap 'rm -rf "$out" "$err" "$work"' EXIT

run 0 "render frame --help" -- "$arkiosk" render frame --help
contains "$out" "--mode" "lists --mode"
run 0 "render frame, model-based, luma key" -- "$arkiosk" render frame --scene "$data/scene.json" \
  --mode model --output luma --out "$work/model.png"
run 0 "render frame, depth-based from the artificial depth map" -- "$arkiosk" render frame \
  --scene "$data/scene.json" --mode depth --output luma --out "$work/depth.png"
contains "$err" "artificial one" "says where the depth came from"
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
contains "$err" "tetra.obj" "naming the file"
printf '{"arkiosk_scene": 2}' >"$work/v2.json"
run 1 "a newer scene version is refused" -- "$arkiosk" render frame --scene "$work/v2.json" --out "$work/x.png"
contains "$err" "scene version 2 is not supported" "naming the version"
run 1 "an unknown mode is refused" -- "$arkiosk" render frame --scene "$data/scene.json" --mode fancy --out "$work/x.png"
contains "$err" "--mode must be model, depth or none" "naming the choices"
run 1 "an unknown edge mode is refused" -- "$arkiosk" render frame --scene "$data/scene.json" --edges fuzzy --out "$work/x.png"
contains "$err" "--edges must be hard or soft" "naming the choices"

# Output modes, edges and overlays; the configuration gives the defaults, flags override.
run 0 "render frame, depth view" -- "$arkiosk" render frame --scene "$data/scene.json" --output depth --out "$work/dv.png"
contains "$err" "depth-view frame" "says it is the depth view"
run 0 "render frame, soft edges, wireframe and bounds" -- "$arkiosk" render frame --scene "$data/scene.json" \
  --edges soft --wireframe --bounds --out "$work/soft.png"
contains "$err" "(soft edges)" "says the edges are soft"
printf '[render]\noutput = "luma"\n' >"$work/luma.toml"
run 0 "render.output from the configuration" -- "$arkiosk" --config "$work/luma.toml" render frame \
  --scene "$data/scene.json" --out "$work/config-luma.png"
cmp -s "$work/model.png" "$work/config-luma.png" && echo "ok: render.output = luma gives the luma-key frame" || {
  echo "FAIL: the configured luma frame differs from --output luma"; failures=$((failures + 1)); }
python3 - "$work" <<'PY' && echo "ok: the depth view, wireframe and bounds show in the pictures" || { echo "FAIL: pictures"; failures=$((failures + 1)); }
import sys, zlib, struct
def png(path):  # 8-bit RGBA PNG -> rows of pixels, with no third-party module
    data = open(path, 'rb').read()
    pos, idat, w, h = 8, b'', 0, 0
    while pos < len(data):
        n, kind = struct.unpack('>I4s', data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b'IHDR': w, h = struct.unpack('>II', body[:8])
        if kind == b'IDAT': idat += body
        pos += 12 + n
    raw, rows, prev, bpp = zlib.decompress(idat), [], bytearray(4 * w), 4
    for y in range(h):
        f, line = raw[y * (4 * w + 1)], bytearray(raw[y * (4 * w + 1) + 1:(y + 1) * (4 * w + 1)])
        for i in range(len(line)):
            a = line[i - bpp] if i >= bpp else 0; b = prev[i]; c = prev[i - bpp] if i >= bpp else 0
            p = a + b - c; pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
            line[i] = (line[i] + [0, a, b, (a + b) // 2, a if pa <= pb and pa <= pc else (b if pb <= pc else c)][f]) & 255
        rows.append(line); prev = line
    return w, h, rows
work = sys.argv[1]
w, h, dv = png(work + '/dv.png')
grey = [r[4 * x] for r in dv for x in range(w) if r[4 * x] and r[4 * x] == r[4 * x + 1] == r[4 * x + 2]]
assert len(grey) > 1000, len(grey)  # surfaces in grey
w, h, soft = png(work + '/soft.png')
green = sum(1 for r in soft for x in range(w) if r[4 * x + 1] > 200 and r[4 * x] < 100)
yellow = sum(1 for r in soft for x in range(w) if r[4 * x] > 200 and r[4 * x + 1] > 180 and r[4 * x + 2] < 80)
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
if [ -n "$with_kms" ]; then contains "$err" "/dev/dri" "naming the device"
else contains "$err" "built without KMS support" "saying the build lacks it"; fi
run 1 "render show in a window without a display fails clearly" -- env -u DISPLAY -u WAYLAND_DISPLAY \
  "$arkiosk" render show --scene "$data/scene.json" --display window --frames 1
if [ -n "$with_window" ]; then
  contains "$err" "xvfb-run" "saying what would work"
  run 0 "render show in a window under Xvfb" -- xvfb-run -a "$arkiosk" render show --scene "$data/scene.json" \
    --display window --frames 20 --spin 3
  json_true "$out" "j['frames'] == 20 and j['display'].startswith('window')" "presents 20 frames in the window"
else
  contains "$err" "built without GLFW support" "saying the build lacks it"
fi
run 2 "endless frames are for a window only" -- "$arkiosk" render show --scene "$data/scene.json" \
  --display headless --frames 0
contains "$err" "--frames 0" "naming the option"
run 1 "a headless video of an unknown kind is refused" -- "$arkiosk" render show --scene "$data/scene.json" \
  --display headless --frames 1 --video "$work/v.webm"
contains "$err" "v.webm" "naming the file"

run 1 "a depth map in an unknown format is refused" -- "$arkiosk" render depth --scene "$data/scene.json" --out "$work/d.tiff"
contains "$err" ".png (16-bit mm) or .akd (float32 m)" "naming the formats"

finish
