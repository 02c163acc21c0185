#!/usr/bin/env bash
# Fault: a full disk during a save (issue 11). The state directory sits on a small tmpfs
# of its own; the real `arkiosk calibrate pointer --save` replaces a stored calibration
#   1. with no byte free: the save fails at its first write (the last good copy);
#   2. with one page free: the last good copy fits, the new document does not;
#   3. with room again: the save goes through.
# Each failure must exit 1 with a message that names the file and "No space left on
# device", leave the stored document byte for byte as it was, and leave no temporary file.
# Mounting needs root (CAP_SYS_ADMIN); without it the test is skipped (exit 77).
# usage: full_disk_test.sh ARKIOSK PIVOT_DIR
set -u
arkiosk=$1
pivot=$2
source "$(dirname "$0")/../lib/cli_assert.sh"
disk=$(mktemp -d)
if ! mount -t tmpfs -o size=512k,mode=0755 arkiosk-full-disk "$disk" 2>/dev/null; then
  rmdir "$disk"
  echo "SKIP: cannot mount a tmpfs here (needs root); a full disk was not tried"
  exit 77
fi
before=$(mktemp) pid_file=$(mktemp)
trap 'umount "$disk"; rmdir "$disk"; rm -f "$out" "$err" "$before" "$pid_file"' EXIT
state=$disk/state
clean=(--poses "$pivot/pivotCalibrationData.txt" --units mm)
outliers=(--poses "$pivot/pivotCalibrationDataWithOutliers.txt" --units mm --robust)

run 0 "a pointer calibration is saved on the small disk" -- "$arkiosk" calibrate pointer "${clean[@]}" --save --state-dir "$state"
cp "$state/pointer.json" "$before"

unchanged() {  # WHAT
  cmp -s "$state/pointer.json" "$before" && echo "ok: $1: pointer.json is byte for byte as it was" \
    || { echo "FAIL: $1: pointer.json changed"; failures=$((failures + 1)); }
  local temps
  temps=$(find "$state" -name '*.tmp-*' | wc -l)
  [ "$temps" -eq 0 ] && echo "ok: $1: no temporary file left" || { echo "FAIL: $1: $temps temporary files left"; failures=$((failures + 1)); }
}

# A save's temporary files are named for its process, ".pointer.json.tmp-PID-N" (N counts
# the process's temporary files from 0): the failing saves are run through this, which
# keeps the pid, so that their messages are known whole.
known_pid() { bash -c 'echo $$ >"$0"; exec "$@"' "$pid_file" "$@"; }

# 1. Not a byte free.
dd if=/dev/zero of="$disk/fill" bs=4k 2>/dev/null
echo "free on the state's disk: $(df -k --output=avail "$disk" | tail -1 | tr -d ' ') KiB"
run 1 "with the disk full, the save fails" -- known_pid "$arkiosk" calibrate pointer "${outliers[@]}" --save --state-dir "$state"
echo "it said: $(grep -i 'space\|not saved' "$err" | sed 's/^.*\] //' | tr '\n' '|')"
# Its first write, the last good copy, is the one that fails.
says "$err" "state document 'pointer' not saved (the stored one is unchanged): cannot write $state/.pointer.prev.json.tmp-$(cat "$pid_file")-0: No space left on device" \
  "the message says the disk is full, and names the file it could not write"
says "$err" "not saved: the stored pointer calibration is left as it was" "and that nothing was replaced"
unchanged "full disk"
[ ! -e "$state/pointer.prev.json" ] && echo "ok: no partial last good copy either" || { echo "FAIL: a pointer.prev.json appeared"; failures=$((failures + 1)); }

# 2. One page free: room for the last good copy, none for the new document.
rm "$disk/fill"
avail_kib=$(df -k --output=avail "$disk" | tail -1 | tr -d ' ')
dd if=/dev/zero of="$disk/fill" bs=1k count=$((avail_kib - 4)) 2>/dev/null
echo "free on the state's disk: $(df -k --output=avail "$disk" | tail -1 | tr -d ' ') KiB"
run 1 "with one page free, the save fails" -- known_pid "$arkiosk" calibrate pointer "${outliers[@]}" --save --state-dir "$state"
# The last good copy is written (temporary file 0), the new document (1) is not.
says "$err" "state document 'pointer' not saved (the stored one is unchanged): cannot write $state/.pointer.json.tmp-$(cat "$pid_file")-1: No space left on device" \
  "the message says the disk is full"
unchanged "one page free"

# 3. Room again.
rm "$disk/fill"
run 0 "with room again, the save goes through" -- "$arkiosk" calibrate pointer "${outliers[@]}" --save --state-dir "$state"
cmp -s "$state/pointer.prev.json" "$before" && echo "ok: the document it replaced is the last good copy" \
  || { echo "FAIL: pointer.prev.json is not the document replaced"; failures=$((failures + 1)); }
cmp -s "$state/pointer.json" "$before" && { echo "FAIL: pointer.json did not change"; failures=$((failures + 1)); } \
  || echo "ok: pointer.json holds the new calibration"
finish
