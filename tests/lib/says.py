"""Does some line of a file say a message, whole? (tests/lib/cli_assert.sh: says, said)

usage: says.py FILE MESSAGE [DESCRIPTION [NAME]]
Exit 0 when a line of FILE is exactly MESSAGE once its log prefix is taken off, else 1.
With a DESCRIPTION it prints "ok: DESCRIPTION", or a FAIL line with the message wanted
and the lines of FILE (called NAME there) closest to it, or its last lines when none is
close; without, nothing.

The prefix is what host/core/src/log.cpp puts before every log line, "[%H:%M:%S.%e]
[%n] [%^%l%$] ", as in "[21:19:57.123] [calib] [warning] ". The time changes every run
and the logger and level are not the message, so a line is compared without them. The
colour codes of %^ %$ appear only when stderr is a terminal, but are allowed for.
"""
import difflib
import re
import sys

COLOUR = r"(?:\x1b\[[0-9;]*m)?"
PREFIX = re.compile(r"\[\d\d:\d\d:\d\d\.\d{3}\] \[[^\]]*\] \[" + COLOUR + r"[a-z]+" + COLOUR + r"\] ")


def message(line):
    m = PREFIX.match(line)
    return line[m.end():] if m else line


def main():
    path, wanted = sys.argv[1], sys.argv[2]
    what = sys.argv[3] if len(sys.argv) > 3 else None
    name = sys.argv[4] if len(sys.argv) > 4 else path
    with open(path, encoding="utf-8", errors="replace") as f:
        lines = [message(line) for line in f.read().split("\n") if line]
    if wanted in lines:
        if what is not None:
            print(f"ok: {what}")
        return 0
    if what is not None:
        print(f"FAIL: {what}: no line of {name} says:\n  | {wanted}")
        closest = difflib.get_close_matches(wanted, lines, n=3, cutoff=0.5)
        print(f"  closest of its {len(lines)} lines:" if closest else f"  none of its {len(lines)} lines is close; the last:")
        for line in closest or lines[-5:]:
            print(f"  | {line}")
    return 1


if __name__ == "__main__":
    sys.exit(main())
