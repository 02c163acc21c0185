#!/usr/bin/env python3
"""Beside a long fault run: keeps the frames that show what the user saw, and deletes the rest.

The appliance's event stream (--events; docs/events.md) gives the frame at which it
noticed each fault and each return: device_lost (tracker) at frame N, then
device_connected (tracker) at frame M. The appliance notices before it draws, so frames N
to M-1 are exactly those it drew while it knew the tracker was out, and every one of them
must say so; frames from M on, until the next loss, must not. The same for camera_stalled
and camera_frames_again. For each such interval the frame in its middle is kept as
KEEP/<event>-N.png, whatever the load: a frame a fixed count after the fault fell outside
a short fault on a busy machine. An interval still open when the run stops ends at the
newest frame; one open for over 150 frames is sampled 75 frames in. Frames more than 150
behind the newest and before every interval still open are deleted once no longer
wanted, so a run of minutes does not fill the disk. Stops once the file STOP exists,
after a last pass.

usage: keep_frames.py EVENTS FRAMES_DIR KEEP_DIR STOP_FILE
"""
import os
import re
import shutil
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "lib"))
import events as event_stream  # noqa: E402

stream, frames, keep, stop = sys.argv[1:5]
# Each fault's start and end: (tag, type, fields); an event's interval runs to the next
# event of the same pair.
PAIRS = (
    (("tracker-lost", "device_lost", {"device": "tracker"}), ("tracker-connected", "device_connected", {"device": "tracker"})),
    (("camera-stalled", "camera_stalled", {}), ("camera-frames-again", "camera_frames_again", {})),
)
frame_re = re.compile(r"^f-(\d+)\.png$")
os.makedirs(keep, exist_ok=True)


def intervals(events):
    """(tag, first, last) of each interval; last is None while it is still open."""
    found = []
    for pair in PAIRS:
        marks = sorted(
            ((x["t_ns"], tag, x["frame"]) for tag, type_, fields in pair for x in event_stream.of(events, type_, **fields)),
        )
        marks = [(tag, frame) for _, tag, frame in marks]
        for (tag, first), nxt in zip(marks, marks[1:] + [None]):
            found.append((f"{tag}-{first}", first, None if nxt is None else nxt[1] - 1))
    return found


def one_pass(final):
    try:
        events = event_stream.load(stream)
    except FileNotFoundError:
        return
    except event_stream.MalformedStream as error:  # the test's own check reports it; keep deleting
        print(f"keep_frames.py: {error}", file=sys.stderr)
        events = []
    numbers = sorted(int(m.group(1)) for f in os.listdir(frames) if (m := frame_re.match(f)))
    if not numbers:
        return
    newest = numbers[-1]
    wanted = {}  # frame number -> where it is kept
    hold_from = newest - 150  # frames before this may go, unless wanted
    for tag, first, last in intervals(events):
        if last is None:
            if final:
                last = newest
            elif newest - first > 150:
                last = first + 150  # open for long enough to sample now, 75 frames in
            else:
                hold_from = min(hold_from, first)  # its middle is not known yet
                continue
        if last < first:
            continue  # noticed and over within one frame: no frame was drawn during it
        middle = first + (last - first) // 2
        target = wanted[middle] = os.path.join(keep, f"{tag}.png")
        src = os.path.join(frames, f"f-{middle:05d}.png")
        if not os.path.exists(target) and os.path.exists(src) and (middle < newest or final):
            shutil.copyfile(src, target)
    for n in numbers:
        if n < hold_from and (n not in wanted or os.path.exists(wanted[n])):
            os.remove(os.path.join(frames, f"f-{n:05d}.png"))


while not os.path.exists(stop):
    one_pass(final=False)
    time.sleep(0.2)
one_pass(final=True)
