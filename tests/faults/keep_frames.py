#!/usr/bin/env python3
"""Beside a long fault run: keeps the frames that show what the user saw, and deletes the rest.

For every line of LOG that says one of EVENTS and ends in "(frame N)", frame N+OFFSET
(what the screen showed OFFSET frames after the appliance noticed) is copied to
KEEP/<event>-N.png. Frames more than 150 behind the newest are deleted, so a run of
minutes does not fill the disk. Stops once the file STOP exists, after a last pass.

usage: keep_frames.py LOG FRAMES_DIR KEEP_DIR STOP_FILE OFFSET
"""
import os
import re
import shutil
import sys
import time

log, frames, keep, stop = sys.argv[1:5]
offset = int(sys.argv[5])
EVENTS = ("tracker: lost", "tracker: connected", "camera stalled", "camera: frames again")
line_re = re.compile(r"(" + "|".join(re.escape(e) for e in EVENTS) + r").*\(frame (\d+)\)")
frame_re = re.compile(r"^f-(\d+)\.png$")
os.makedirs(keep, exist_ok=True)
wanted = {}  # frame number -> the name to keep it as


def one_pass():
    try:
        text = open(log, errors="replace").read()
    except FileNotFoundError:
        return
    for m in line_re.finditer(text):
        tag = m.group(1).replace(":", "").replace(" ", "-")
        n = int(m.group(2))
        wanted.setdefault(n + offset, f"{tag}-{n}.png")
    numbers = sorted(int(m.group(1)) for f in os.listdir(frames) if (m := frame_re.match(f)))
    if not numbers:
        return
    newest = numbers[-1]
    for n in numbers:
        name = wanted.get(n)
        src = os.path.join(frames, f"f-{n:05d}.png")
        if name and n < newest and not os.path.exists(os.path.join(keep, name)):
            shutil.copyfile(src, os.path.join(keep, name))
        if n < newest - 150 and (n not in wanted or os.path.exists(os.path.join(keep, wanted[n]))):
            os.remove(src)


while not os.path.exists(stop):
    one_pass()
    time.sleep(0.2)
one_pass()
