#!/usr/bin/env python3
"""scripts/test-report against JUnit files written here: a skip the allow-list names for
this build passes and is printed with its reason, one it does not name (or names for
another build) fails, a bad allow-list line is named, times over budget are printed."""
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "lib"))
from checks import check, finish  # noqa: E402

REPORT = Path(__file__).resolve().parents[2] / "scripts" / "test-report"

JUNIT = """<?xml version="1.0" encoding="UTF-8"?>
<testsuite name="t" tests="3">
  <testcase name="Fast.Case" classname="Fast.Case" time="0.5" status="run"><system-out>ok</system-out></testcase>
  <testcase name="Slow.Case" classname="Slow.Case" time="31.5" status="run"><system-out>ok</system-out></testcase>
  <testcase name="hil_x.Suite.Skips" classname="hil_x.Suite.Skips" time="0.1" status="notrun">
    <skipped message="SKIP_REGULAR_EXPRESSION_MATCHED"/>
    <system-out>[ RUN      ] Suite.Skips
/src/x_test.cpp:12: Skipped
the reason the case gave
[  SKIPPED ] Suite.Skips (0 ms)</system-out>
  </testcase>
  <testcase name="a_script" classname="a_script" time="200" status="run"><system-out>ok</system-out></testcase>
  <testcase name="skipping_script" classname="skipping_script" time="1" status="notrun">
    <skipped message="SKIP_RETURN_CODE=77"/>
    <system-out>ok: a part
SKIP: this part needs root
0 failed</system-out>
  </testcase>
</testsuite>
"""



def report(preset, allow_text):
    with tempfile.TemporaryDirectory() as d:
        junit, allow = Path(d) / "j.xml", Path(d) / "allow.txt"
        junit.write_text(JUNIT)
        allow.write_text(allow_text)
        r = subprocess.run([sys.executable, str(REPORT), preset, str(junit), str(allow)], capture_output=True, text=True)
        return r.returncode, r.stdout + r.stderr


rc, out = report("ci", "# nothing allowed\n")
check("an unlisted skip fails the build", rc == 1 and "SKIPPED AND NOT ALLOWED in ci: hil_x.Suite.Skips" in out)
check("and its reason is printed", "the reason the case gave" in out)
check("a GTest case over 30 s is printed", "over budget: Slow.Case took 31.5 s (budget 30 s)" in out)
check("a script over 180 s is printed", "over budget: a_script took 200.0 s (budget 180 s)" in out)
check("a case under its budget is not", "over budget: Fast.Case" not in out)
check("a script's reason is its SKIP line", "skipping_script: SKIP: this part needs root" in out)
check("the slowest come first", out.index("200.0 s  a_script") < out.index("31.5 s  Slow.Case"))

rc, out = report("ci", "ci,asan-ubsan  hil_x\\.Suite\\.Skips  it needs a thing\n*  skipping_script  needs root\n")
check("a skip listed for this build passes", rc == 0 and "allowed by allow.txt:1 (it needs a thing)" in out)
rc, out = report("tsan", "ci,asan-ubsan  hil_x\\.Suite\\.Skips  it needs a thing\n")
check("but not in a build it is not listed for", rc == 1)
rc, out = report("tsan", "*  hil_x\\..*  every build\n*  skipping_script  needs root\n")
check("'*' lists it for every build", rc == 0)
rc, out = report("ci", "ci  hil_x  a part of the name is not the name\n")
check("the pattern must match the whole name", rc == 1)
rc, out = report("ci", "ci  hil_x\\.Suite\\.Skips\n")
check("an entry without a reason is refused, naming its line", rc == 1 and "allow.txt:1: want 'PRESETS TEST_REGEX REASON'" in out)
rc, out = report("ci", "ci  hil_x(  a reason\n")
check("a bad regular expression is named", rc == 1 and "'hil_x(' is not a regular expression" in out)

sys.exit(finish())
