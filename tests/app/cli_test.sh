#!/usr/bin/env bash
# The arkiosk command as a user runs it: help, version, configuration errors, exit codes.
# usage: cli_test.sh ARKIOSK DATA_DIR
set -u
arkiosk=$1
data=$2
source "$(dirname "$0")/../lib/cli_assert.sh"
# expect CODE DESCRIPTION -- ARGS...: runs arkiosk with ARGS.
expect() {
  local want=$1 what=$2
  shift 3
  run "$want" "$what" -- "$arkiosk" "$@"
}

expect 0 "--help" -- --help
subcommands="{'demo', 'self-check', 'run', 'calibrate', 'register', 'tracker', 'camera', 'render', 'drop', 'config'}"
help_true "$out" "s['Subcommands'] == $subcommands" "--help lists every subcommand, and no other"

expect 0 "--version" -- --version
# The version is the project's (CMakeLists.txt), whole.
version=$(sed -n 's/^project(arkiosk VERSION \([0-9.]*\) .*/\1/p' "$(dirname "$0")/../../CMakeLists.txt")
says "$out" "arkiosk $version" "--version prints the version"

expect 2 "a bad key in --config is a usage error" -- --config "$data/bad-key.toml"
says "$err" "arkiosk: configuration rejected:" "the configuration is refused"
says "$err" "$data/bad-key.toml:3:1: unknown key 'camera.widht' = 640; did you mean 'camera.width'?" \
  "the message names the file, line, key and value, and suggests the right key"

expect 2 "near beyond far is refused" -- --config "$data/bad-value.toml" config check
says "$err" "$data/bad-value.toml: render.near_m = 5.000000 must be less than render.far_m = 1.000000" "both keys are named"

expect 2 "a TOML syntax error is refused" -- --config "$data/bad-syntax.toml" config check
# After "not valid TOML: " is toml++'s own account of the error.
says "$err" "$data/bad-syntax.toml:1:8: not valid TOML: Error while parsing table header: expected ']', saw '\n'" \
  "the syntax error names the file and line"

expect 2 "a missing --config file is a usage error" -- --config "$data/absent.toml" self-check
says "$err" "--config: File does not exist: $data/absent.toml" "the missing file is named"

expect 2 "an unknown subcommand is a usage error" -- frobnicate
expect 2 "an unknown log level is a usage error" -- --log-level loud config check
says "$err" "arkiosk: log level 'loud' is not one of trace, debug, info, warn, error, critical, off" "the bad level is named"

demo_out=$(mktemp -d)
expect 2 "an unknown demo output is a usage error" -- demo --output rainbow --headless --out "$demo_out"
says "$err" "--output: 'rainbow' is not one of composite, luma, alpha or depth" "the bad output and the choices are named"
expect 2 "an unknown demo scene is a usage error" -- demo --scene garden --headless --out "$demo_out"
says "$err" "--scene must be table, doorway, wall or all, not 'garden'" "the bad scene is named"
[ -z "$(ls -A "$demo_out")" ] && echo "ok: a refused demo writes nothing" || {
  echo "FAIL: a refused demo wrote into its --out"; failures=$((failures + 1)); }
rm -rf "$demo_out"

expect 0 "a good configuration passes config check" -- --config "$data/good.toml" config check
expect 0 "config show prints the effective values" -- --config "$data/good.toml" config show
toml_true "$out" "t['camera']['width'] == 800" "config show reflects the file"
toml_true "$out" "t['log']['level'] == 'warn'" "config show reflects the log level"

shown=$(mktemp)
"$arkiosk" --config "$data/escapes.toml" config show >"$shown"
expect 0 "config show writes strings that load back" -- --config "$shown" config show
toml_true "$out" "t['state']['dir'] == r'C:\\state \"quoted\"'" "the escaped string survives the round trip"
rm -f "$shown"

expect 0 "--log-level shows in config show" -- --log-level debug config show
toml_true "$out" "t['log']['level'] == 'debug'" "the flag is the effective level"

expect 0 "the self-check passes with the widest allowed clip range" -- --config "$data/extreme-range.toml" self-check
expect 0 "the self-check passes with a range that does not hold 1 m" -- --config "$data/short-range.toml" self-check
json_true "$out" "j['checks']['depth']['step_mm_at_1m'] is None" "no step is reported for a depth outside the range"

expect 0 "the self-check runs" -- --config "$data/good.toml" self-check
json_true "$out" "j['ok'] is True" "its JSON reports success"
python3 -c "
import json, sys
j = json.load(open(sys.argv[1]))['gravity']
assert all(j[o]['stop'] == 'resting' and len(j[o]['contacts']) == 3 for o in ('block', 'ball', 'bottle')), j
assert all(abs(c['world'][2] - 0.75) < 0.002 for o in ('block', 'ball', 'bottle') for c in j[o]['contacts'])
" "$out" && echo "ok: the self-check drops the block, the ball and the bottle onto the table top (z = 0.75 m)" \
  || { echo "FAIL: the self-check's drops"; failures=$((failures + 1)); }

state=$(mktemp -d)
printf '[state]\ndir = "%s"\n' "$state" >"$state/run.toml"
expect 0 "run with no camera comes up, says so and keeps looking" -- --config "$state/run.toml" run --display headless --max-s 2.5
says "$err" 'camera missing: no camera is attached (libcamera found none); retrying every 1 s' "naming what is missing"
says "$err" 'calibration: pointer: not calibrated; manipulation off' "saying what is not calibrated"
json_true "$out" "j['ended'] == '--max-s'" "and ends when asked"
frames=$(mktemp -d)
"$arkiosk" render show --scene "$data/render/scene.json" --display headless --frames 1 --frames-out "$frames/f-%d.png" >/dev/null 2>&1
size=$(python3 -c "import json,sys; c=json.load(open(sys.argv[1]))['camera']; print(c['width'], c['height'])" "$data/render/scene.json")
printf '[camera]\nsource = "file"\nfile = "%s/f-0.png"\nwidth = %s\nheight = %s\n[state]\ndir = "%s"\n' \
  "$frames" ${size% *} ${size#* } "$state" >"$frames/file.toml"
expect 0 "run with a working camera renders its frames" -- --config "$frames/file.toml" run --display headless \
  --max-s 2.5 --frames-out "$frames/run-%d.png"
# The file is there from the start: the camera opens before the first frame.
says "$err" "camera: file $frames/f-0.png at 30 Hz, looped (frame 0)" "opening the camera"
test -s "$frames/run-0.png" && echo "ok: and writes them" || { echo "FAIL: no frame written"; failures=$((failures + 1)); }
rm -rf "$state"
rm -rf "$frames"

finish
