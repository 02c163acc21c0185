#!/usr/bin/env bash
# The box build's Debian package as a kiosk builder meets it: cpack makes it, lintian
# finds no error in it, dpkg installs it on this machine (the service user, the unit, the
# rules, the configuration as a conffile), and the installed program runs its self-check
# and renders figure 4.1 from the installed files alone: the source tree is hidden from
# it (a private mount namespace with an empty folder over it), and its frame must equal,
# pixel for pixel, the build's own rendering of the source tree's scene. Then the
# package is purged, and nothing of it stays. Root only (it installs): exit 77 otherwise.
# usage: deb_test.sh BOX_BUILD_DIR
set -u
build=$(cd "$1" && pwd)
src=$(cd "$(dirname "$0")/../.." && pwd)
source "$src/tests/lib/cli_assert.sh"
if [ "$(id -u)" -ne 0 ]; then
  echo "SKIP: installs a package: run as root"
  exit 77
fi
if dpkg-query -W -f='${Status}' arkiosk 2>/dev/null | grep -q installed; then
  echo "FAIL: an arkiosk package is installed on this machine already; this test installs and purges its own (dpkg --purge arkiosk first)"
  exit 1
fi
work=$(mktemp -d)
trap 'dpkg --purge arkiosk >/dev/null 2>&1; rm -rf "$work" "$out" "$err"' EXIT

run 0 "cpack makes the package" -- cpack --config "$build/CPackConfig.cmake" -B "$work/pkg"
deb=$(ls "$work"/pkg/arkiosk_*_"$(dpkg --print-architecture)".deb 2>/dev/null | head -1)
[ -f "$deb" ] || { echo "FAIL: no arkiosk_VERSION_$(dpkg --print-architecture).deb in $work/pkg:"; ls "$work/pkg"; cat "$out"; exit 1; }
version=$(dpkg-deb -f "$deb" Version)
[ "$(basename "$deb")" = "arkiosk_${version}_$(dpkg --print-architecture).deb" ] ||
  { echo "FAIL: package file name $(basename "$deb") is not arkiosk_VERSION_ARCH.deb"; failures=$((failures + 1)); }

# lintian: no error (warnings are printed for the reader).
lintian --tag-display-limit 0 "$deb" >"$work/lintian.txt" 2>&1
cat "$work/lintian.txt"
if grep -q '^E:' "$work/lintian.txt"; then
  echo "FAIL: lintian reports errors (above)"; failures=$((failures + 1))
fi

# What it declares and carries.
dpkg-deb -f "$deb" Depends >"$work/depends.txt"
# The libraries it links (readelf's NEEDED: glibc, OpenCV, glog for Ceres, libcamera,
# hidapi, libgpiod 1.6, EGL) and what the postinst and the overlay need.
for want in libc6 libopencv-core406 libgoogle-glog0v6 libcamera0.0.3 libhidapi-hidraw0 libgpiod2 libegl1 fonts-dejavu-core adduser; do
  grep -q "$want" "$work/depends.txt" ||
    { echo "FAIL: Depends lacks $want: $(cat "$work/depends.txt")"; failures=$((failures + 1)); }
done
dpkg-deb -c "$deb" | awk '{print $6}' | sed 's|^\./|/|' >"$work/files.txt"
for want in /usr/bin/arkiosk /etc/arkiosk/arkiosk.toml /lib/systemd/system/arkiosk.service \
            /lib/udev/rules.d/70-arkiosk.rules /usr/share/arkiosk/scenes/table.json \
            /usr/share/arkiosk/deploy.md /usr/share/doc/arkiosk/copyright /usr/share/doc/arkiosk/changelog.gz; do
  grep -qx "$want" "$work/files.txt" || { echo "FAIL: the package lacks $want"; failures=$((failures + 1)); }
done

run 0 "dpkg installs it" -- dpkg -i "$deb"
run 0 "the service user exists, in the camera's and the GPU's groups" -- id arkiosk
for group in arkiosk video render; do
  getent group "$group" >/dev/null || { [ "$group" != arkiosk ] && continue; }  # render: systemd's, where it has made it
  id -nG arkiosk | tr ' ' '\n' | grep -qx "$group" ||
    { echo "FAIL: user arkiosk is not in group $group: $(id arkiosk)"; failures=$((failures + 1)); }
done
[ "$(stat -c '%U:%G %a' /etc/arkiosk/arkiosk.toml)" = "root:arkiosk 640" ] ||
  { echo "FAIL: /etc/arkiosk/arkiosk.toml is $(stat -c '%U:%G %a' /etc/arkiosk/arkiosk.toml), not root:arkiosk 640"; failures=$((failures + 1)); }
dpkg-query --control-show arkiosk conffiles 2>/dev/null | grep -qx /etc/arkiosk/arkiosk.toml ||
  { echo "FAIL: /etc/arkiosk/arkiosk.toml is not a conffile"; failures=$((failures + 1)); }
run 0 "systemd accepts the installed unit" -- systemd-analyze verify --man=no /lib/systemd/system/arkiosk.service

# The installed program, with the source and build trees hidden from it.
cat >"$work/installed.sh" <<SH
set -e
mount -t tmpfs none "$src"
[ -z "\$(ls -A "$src")" ]
cd "$work"
/usr/bin/arkiosk --events "$work/self-check.events" self-check --scene table >"$work/self-check.json"
/usr/bin/arkiosk render frame --scene table --mode model --out "$work/fig-4.1-installed.png"
SH
run 0 "the installed arkiosk runs its self-check and renders figure 4.1 with the source tree hidden" -- unshare -m --propagation private bash "$work/installed.sh"
json_true "$work/self-check.json" 'j["ok"] is True and all(c["ok"] for c in j["checks"].values())' "self-check: every check passed"
json_true "$work/self-check.json" 'all(j["gravity"][o]["stable"] for o in ("ball", "block", "bottle"))' "self-check: the ball, block and bottle rest on the table"
run 0 "the build renders the source tree's table scene" -- \
  "$build/host/app/arkiosk" render frame --scene "$src/hil/scenes/table.json" --mode model --out "$work/fig-4.1-build.png"
run 0 "the installed program's figure 4.1 equals the build's, pixel for pixel" -- \
  /usr/bin/python3 -c 'import sys; from PIL import Image, ImageChops; a, b = (Image.open(p).convert("RGB") for p in sys.argv[1:]); \
sys.exit(0 if a.size == b.size == (1280, 720) and ImageChops.difference(a, b).getbbox() is None else 1)' \
  "$work/fig-4.1-installed.png" "$work/fig-4.1-build.png"

run 0 "dpkg purges it" -- dpkg --purge arkiosk
for gone in /usr/bin/arkiosk /etc/arkiosk /lib/systemd/system/arkiosk.service /usr/share/arkiosk; do
  [ ! -e "$gone" ] || { echo "FAIL: $gone is still there after the purge"; failures=$((failures + 1)); }
done
if getent passwd arkiosk >/dev/null; then echo "FAIL: user arkiosk is still there after the purge"; failures=$((failures + 1)); fi
finish
