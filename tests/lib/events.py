#!/usr/bin/env python3
"""Reads an arkiosk event stream (--events PATH; docs/events.md): JSON lines, one event each,
{"t_ns": ..., "type": ..., fields...}. The tests judge what the appliance did from it, not
from its log's wording.

A stream must be well formed, or the reader fails naming the line: each line a JSON object
with an integer t_ns (never going back) and a string type. A last line without its newline
is one being written (or cut short by a full disk) and is left out.

As a program:
  events.py FILE true EXPR     exits 0 when EXPR holds, 1 when not
  events.py FILE value EXPR    prints EXPR's value (a list one item a line)
EXPR is Python over e (every event, in order), of(TYPE, **FIELDS) (the events of that
type whose fields equal those given), band_mismatches(DEVICE, NAME) (see below) and re, e.g.
  events.py run.jsonl true "len(of('device_lost', device='tracker')) == 3"
Exit 3 when the stream is malformed or EXPR cannot be evaluated.
"""
import json
import re
import sys


class MalformedStream(Exception):
    pass


def load(path):
    """The events in PATH, in order."""
    with open(path, encoding="utf-8", errors="replace") as f:
        text = f.read()
    lines = text.split("\n")
    if lines and lines[-1] != "":
        lines = lines[:-1]  # being written
    events, last_t = [], None
    for number, line in enumerate(lines, 1):
        if line == "":
            continue
        try:
            event = json.loads(line)
        except json.JSONDecodeError as error:
            raise MalformedStream(f"{path}:{number}: not JSON ({error}): {line[:120]}") from None
        if not isinstance(event, dict) or not isinstance(event.get("t_ns"), int) or not isinstance(event.get("type"), str):
            raise MalformedStream(f"{path}:{number}: not an event (an object with an integer t_ns and a string type): {line[:120]}")
        if last_t is not None and event["t_ns"] < last_t:
            raise MalformedStream(f"{path}:{number}: t_ns {event['t_ns']} goes back from {last_t}")
        last_t = event["t_ns"]
        events.append(event)
    return events


def of(events, type_, **fields):
    """The events of type_ whose fields equal those given."""
    return [x for x in events if x["type"] == type_ and all(x.get(k) == v for k, v in fields.items())]


def band_mismatches(events, device, name):
    """The frames whose red band does not say, whole, what the events say of DEVICE (named
    NAME on screen): while it is out (after a device_lost or device_missing, until the next
    device_connected) exactly one line "NAME missing: REASON. Retrying." with the latest
    reason given (its trailing dots and spaces dropped, as the appliance does); while it is
    there, none. A device event comes before the frame it was noticed for. Returns
    (frame, wanted, shown) for each frame that is wrong."""
    marks = [x for x in events if x["type"] in ("device_lost", "device_missing", "device_connected")
             and x.get("device") == device]
    wrong, i, reason = [], 0, None
    for frame in of(events, "frame_presented"):
        while i < len(marks) and marks[i]["t_ns"] < frame["t_ns"]:
            reason = None if marks[i]["type"] == "device_connected" else marks[i]["reason"]
            i += 1
        wanted = [] if reason is None else [f"{name} missing: {reason.rstrip('. ')}. Retrying."]
        shown = [line for line in frame["banner"] if line.startswith(f"{name} missing")]
        if shown != wanted:
            wrong.append((frame["frame"], wanted, shown))
    return wrong


def main(argv):
    if len(argv) != 4 or argv[2] not in ("true", "value"):
        print(__doc__.strip(), file=sys.stderr)
        return 2
    path, mode, expr = argv[1:]
    try:
        e = load(path)
    except (OSError, MalformedStream) as error:
        print(f"events.py: {error}", file=sys.stderr)
        return 3
    names = {"e": e, "of": lambda type_, **fields: of(e, type_, **fields), "re": re,
             "band_mismatches": lambda device, name: band_mismatches(e, device, name)}
    try:
        # The test's own expression; its names as globals, so comprehensions see them too.
        value = eval(expr, {"__builtins__": __builtins__, **names})
    except Exception as error:  # noqa: BLE001 - any failure of the expression is the test's to see
        print(f"events.py: {expr}: {type(error).__name__}: {error}", file=sys.stderr)
        return 3
    if mode == "true":
        return 0 if value else 1
    for item in value if isinstance(value, list) else [value]:
        print(item if not isinstance(item, (dict, list)) else json.dumps(item))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
