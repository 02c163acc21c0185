"""An expression over a CLI11 --help's tables holds (tests/lib/cli_assert.sh: help_true).

usage: help.py FILE PYTHON_EXPR DESCRIPTION
The expression sees s: each table's title ("Options", "Subcommands") to the set of the
names it lists. An entry is a line indented by two spaces; its first word is the name,
and an option's aliases are each a name ("-h,--help" gives -h and --help). Lines
indented further carry on the entry above them. Prints "ok: DESCRIPTION" and exits 0
when it holds; else a FAIL line and the tables read, and exits 1.
"""
import collections
import re
import sys

path, expr, what = sys.argv[1:4]
s, table = collections.defaultdict(set), None  # a table not there is empty
for line in open(path, encoding="utf-8", errors="replace").read().split("\n"):
    if re.fullmatch(r"[A-Z][A-Za-z ]*:", line):
        table = s.setdefault(line[:-1], set())
    elif table is not None and re.match(r"  \S", line):
        table.update(line.split()[0].split(","))
    elif not line.strip():
        table = None
if eval(expr, {"s": s}):
    print(f"ok: {what}")
    sys.exit(0)
print(f"FAIL: {what}: not true: {expr}")
for title, names in s.items():
    print(f"  {title}: {' '.join(sorted(names))}")
sys.exit(1)
