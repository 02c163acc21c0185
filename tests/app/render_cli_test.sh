#!/usr/bin/env bash
# `arkiosk render frame|depth` as a user runs them, on tests/app/data/render/scene.json.
# Depth-based occlusion from the real box's artificial depth map (rendered, read back,
# written as .png in mm and .akd in metres, read again) must hide exactly what
# model-based occlusion of the same box hides.
# usage: render_cli_test.sh ARKIOSK DATA_DIR
set -u
arkiosk=$1
data=$2/render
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
run 1 "a depth map in an unknown format is refused" -- "$arkiosk" render depth --scene "$data/scene.json" --out "$work/d.tiff"
contains "$err" ".png (16-bit mm) or .akd (float32 m)" "naming the formats"

finish
