#!/usr/bin/env python3
"""Fault: SIGKILL at random points during saves (issue 11), against the real binary.

`arkiosk calibrate pointer --save` runs again and again on one state directory, its
result alternating between two known documents (the clean pivot recording, and the one
with outliers solved robustly). While it runs, this script watches the directory; once
the save's temporary file appears it waits a random 0-3 ms and kills the process with
SIGKILL, so the kill lands somewhere inside the save: writing the last good copy, its
fsync or rename, writing the new document, its rename, or the directory's fsync.

After every kill, pointer.json must be a whole document, exactly one of the two known
results, the previous trial's or this one's (never torn, never missing), and
pointer.prev.json, when there, a whole one too. The temporary file the dead writer left is
swept by the next start. 100 kills must land inside a save.

usage: killed_save_test.py ARKIOSK PIVOT_DIR
"""
import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import time

arkiosk, pivot = sys.argv[1], sys.argv[2]
RUNS = [
    ["--poses", os.path.join(pivot, "pivotCalibrationData.txt"), "--units", "mm"],
    ["--poses", os.path.join(pivot, "pivotCalibrationDataWithOutliers.txt"), "--units", "mm", "--robust"],
]
TRIALS = 100


def command(which, state):
    return [arkiosk, "--log-level", "warn", "calibrate", "pointer", *RUNS[which], "--save", "--state-dir", state]


def data_of(path):
    """The document's payload, or an error string saying what is wrong with the file."""
    try:
        with open(path, "rb") as f:
            doc = json.loads(f.read())
    except FileNotFoundError:
        return "missing"
    except ValueError as e:
        return f"torn: {e}"
    if not isinstance(doc, dict) or doc.get("arkiosk_state") != 1 or doc.get("kind") != "pointer_calibration":
        return "not a pointer document"
    return json.dumps(doc["data"], sort_keys=True)


def temp_files(state):
    return [e.name for e in os.scandir(state) if ".tmp-" in e.name]


with tempfile.TemporaryDirectory() as work:
    # The two known results, each from a run left alone.
    known = []
    for which in (0, 1):
        d = os.path.join(work, f"known-{which}")
        subprocess.run(command(which, d), check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        known.append(data_of(os.path.join(d, "pointer.json")))
    assert known[0] != known[1], "the two runs must give different documents"

    state = os.path.join(work, "state")
    subprocess.run(command(0, state), check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    current = 0  # which known document pointer.json holds
    rng = random.Random(2026)
    kills = missed = old_kept = new_in_place = debris_swept = 0
    failures = []
    attempts = 0
    while kills < TRIALS and attempts < 5 * TRIALS:
        attempts += 1
        which = 1 - current
        debris = set(temp_files(state))  # what the last dead writer left, swept when this one starts
        p = subprocess.Popen(command(which, state), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        seen = False
        while p.poll() is None:
            if set(temp_files(state)) - debris:
                seen = True
                time.sleep(rng.uniform(0, 0.003))
                p.send_signal(signal.SIGKILL)
                break
        p.wait()
        debris_swept += bool(debris) and not (debris & set(temp_files(state)))
        if not seen or p.returncode != -signal.SIGKILL:
            missed += 1  # the save finished before the kill: not a trial
            if p.returncode == 0:
                current = which
            continue
        kills += 1
        got = data_of(os.path.join(state, "pointer.json"))
        if got == known[current]:
            old_kept += 1
        elif got == known[which]:
            new_in_place += 1
            current = which
        else:
            failures.append(f"kill {kills}: pointer.json is {got[:80]}")
            break
        if os.path.exists(os.path.join(state, "pointer.prev.json")):
            prev = data_of(os.path.join(state, "pointer.prev.json"))
            if prev not in known:
                failures.append(f"kill {kills}: pointer.prev.json is {prev[:80]}")
                break

    # One more start sweeps what the last dead writer left, and saves whole.
    subprocess.run(command(1 - current, state), check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    left = temp_files(state)

print(f"{kills} SIGKILLs inside a save ({missed} runs finished before the kill and did not count): "
      f"the old document kept {old_kept} times, the new one in place {new_in_place} times; "
      f"the next start swept a dead writer's temporary file {debris_swept} times")
if kills < TRIALS:
    failures.append(f"only {kills} of {TRIALS} kills landed inside a save in {attempts} runs")
if old_kept == 0 or new_in_place == 0:
    failures.append("the kills did not land both before and after the rename: the test proves too little")
if left:
    failures.append(f"temporary files left after a clean save: {left}")
for f in failures:
    print("FAIL:", f)
print("ok: never a torn or missing document" if not failures else f"{len(failures)} failed")
sys.exit(1 if failures else 0)
