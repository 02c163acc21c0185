"""ok/FAIL lines and a failure count for the Python tests, as tests/lib/cli_assert.sh
gives them to the shell tests:
    check(DESCRIPTION, OK, DETAIL="")   prints ok: or FAIL: (with DETAIL), counts failures
    finish()                            prints the count; the exit status it returns says it all
"""
failures = 0


def check(what, ok, detail=""):
    global failures
    print(("ok: " if ok else "FAIL: ") + what + ("" if ok or not detail else f" ({detail})"))
    failures += 0 if ok else 1


def finish():
    print(f"{failures} failed")
    return 1 if failures else 0
