#!/bin/bash
# On the host, after display_kms.sh ran in the VM: do the virtual monitor's grabs show
# the frames the headless display renders? Each reference is rendered here by the same
# binary from the same inputs, under qemu-x86_64 -cpu qemu64: the guest's vCPU model
# (hil/vm/run), because the render's CPU-side code rounds differently with AVX2 (3.4 %
# of pixels up to 21 levels apart on this machine kind, none under qemu64).
# usage: display_kms_screens.sh RESULTS/display_kms ARKIOSK
set -u
keep=$1 arkiosk=$2
here=$(cd "$(dirname "$0")" && pwd)
failures=0
as_guest() { timeout 50 qemu-x86_64 -cpu qemu64 "$@"; }  # 5-10 s each here; ctest allows 120 s in all
compare() {  # GRAB REFERENCE: screen_matches.py's verdict
  if /usr/bin/python3 "$here/screen_matches.py" "$1" "$2"; then echo "ok: $(basename "$1")"; else
    echo "FAIL: $(basename "$1") does not show the headless render $(basename "$2")"
    failures=$((failures + 1))
  fi
}
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT

# render show: the scene's own frame, the same at every frame (--spin 0).
as_guest "$arkiosk" render frame --scene table --out "$scratch/show.png" >/dev/null 2>"$scratch/show.err" ||
  { echo "FAIL: the headless reference: $(cat "$scratch/show.err")"; exit 1; }
compare "$keep/show_auto.ppm" "$scratch/show.png"  # 1280x800: 1:1, bars above and below

# arkiosk run: the same configuration on the headless display, one snapshot.
sed -e 's/^backend = "kms"/backend = "headless"/' -e "s|^dir = .*|dir = \"$scratch/state\"|" \
  -e "s|^file = .*|file = \"$keep/camera.png\"|" \
  "$keep/run.toml" >"$scratch/run.toml"
as_guest "$arkiosk" --config "$scratch/run.toml" run --snapshot reference=1 --snapshot-dir "$scratch" \
  --exit-after-snapshots >/dev/null 2>"$scratch/run.err" ||
  { echo "FAIL: the headless run: $(tail -n 3 "$scratch/run.err")"; exit 1; }
compare "$keep/run.ppm" "$scratch/reference.png"  # 1024x768: scaled by 0.8, bars above and below
[ "$failures" -eq 0 ] || exit 1
