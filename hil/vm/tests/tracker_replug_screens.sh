#!/bin/bash
# On the host, after tracker_replug.sh ran in the VM: what its screen showed. Every frame
# drawn while the tracker was out says why in the red band, whole, as the events give it,
# and no frame while it was there does (tests/lib/events.py band_mismatches, on each
# frame's banner); and OCR reads "Tracker missing" on a frame drawn during the first loss
# and not on one drawn after the first return.
# usage: tracker_replug_screens.sh RESULTS/tracker_replug
set -u
keep=$1
here=$(cd "$(dirname "$0")/../../.." && pwd)
events_py=$here/tests/lib/events.py
failures=0
if python3 "$events_py" "$keep/events.jsonl" true "band_mismatches('tracker', 'Tracker') == []"; then
  echo "ok: every frame's band says what the events say of the tracker ($(python3 "$events_py" "$keep/events.jsonl" value "len(of('frame_presented'))") frames)"
else
  echo "FAIL: frames whose band is wrong: $(python3 "$events_py" "$keep/events.jsonl" value "band_mismatches('tracker', 'Tracker')[:3]")"
  failures=$((failures + 1))
fi
ocr() { OMP_THREAD_LIMIT=1 tesseract "$1" stdout -l eng --psm 3 2>/dev/null | tr '\n' ' '; }
lost=$(ocr "$keep/lost.png")
back=$(ocr "$keep/back.png")
echo "OCR, during the first loss: $lost"
echo "OCR, after the first return: $back"
[[ $lost == *"Tracker missing"* ]] && echo "ok: the screen says 'Tracker missing' while it is out" ||
  { echo "FAIL: no 'Tracker missing' on the screen while it is out"; failures=$((failures + 1)); }
[[ $back != *"Tracker missing"* ]] && echo "ok: and no longer once it is back" ||
  { echo "FAIL: 'Tracker missing' is still on the screen after it came back"; failures=$((failures + 1)); }
[ "$failures" -eq 0 ] || exit 1
