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
type whose fields equal those given) and re, e.g.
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
    names = {"e": e, "of": lambda type_, **fields: of(e, type_, **fields), "re": re}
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
