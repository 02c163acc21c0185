#!/usr/bin/env bash
# A missing dependency stops configuration with the Debian package that provides it;
# a backend can be switched off explicitly, and the summary says so.
# usage: missing_dependency_test.sh SOURCE_DIR SCRATCH_DIR
set -u
src=$1
scratch=$2
rm -rf "$scratch"
mkdir -p "$scratch/pkgconfig"
failures=0
log=$scratch/log

check() {  # check DESCRIPTION WANT_EXIT(0|nonzero) TEXT -- cmake args...
  local what=$1 want=$2 text=$3
  shift 4
  cmake -S "$src" -B "$scratch/build" -G Ninja -DARKIOSK_BUILD_BENCH=OFF "$@" >"$log" 2>&1
  local rc=$?
  rm -rf "$scratch/build"
  if { [ "$want" = 0 ] && [ $rc -ne 0 ]; } || { [ "$want" != 0 ] && [ $rc -eq 0 ]; }; then
    echo "FAIL: $what: cmake exited $rc"; tail -20 "$log"; failures=$((failures + 1)); return
  fi
  if ! grep -qF -- "$text" "$log"; then
    echo "FAIL: $what: '$text' not in the output"; tail -20 "$log"; failures=$((failures + 1)); return
  fi
  echo "ok: $what"
}

check "a missing find_package dependency names its Debian package" 1 "Install the Debian package 'libceres-dev'" \
  -- -DCMAKE_DISABLE_FIND_PACKAGE_Ceres=ON

# A pkg-config search path with everything but libcamera.
# pkg-config's own default search path, whatever the architecture.
IFS=: read -r -a search_path <<<"$(pkg-config --variable pc_path pkg-config)"
for dir in "${search_path[@]}"; do
  [ -d "$dir" ] || continue
  for pc in "$dir"/*.pc; do
    case $(basename "$pc") in libcamera*.pc) ;; *) ln -sf "$pc" "$scratch/pkgconfig/" ;; esac
  done
done
export PKG_CONFIG_LIBDIR=$scratch/pkgconfig PKG_CONFIG_PATH=

check "a missing backend library names its package and its switch" 1 "Install the Debian package 'libcamera-dev'" --
grep -qF -- "-DARKIOSK_WITH_LIBCAMERA=OFF" "$log" && echo "ok: the switch is named" \
  || { echo "FAIL: the switch is not named"; failures=$((failures + 1)); }

check "the backend switched off explicitly configures, and the summary says so" 0 \
  "ARKIOSK_WITH_LIBCAMERA: OFF (switched off with -DARKIOSK_WITH_LIBCAMERA=OFF)" -- -DARKIOSK_WITH_LIBCAMERA=OFF

rm -rf "$scratch"
echo "$failures failed"
[ "$failures" -eq 0 ]
