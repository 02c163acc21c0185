#!/usr/bin/env python3
"""The box build carries nothing of the tests' (issue 20): run in the `box` preset, whose
arkiosk is built without test emulation and without umockdev, as the Yocto recipe builds it.

- No verb's --help, at any depth, offers a --test-* option or a "Test only" group, and
  there is no `demo` verb (it drives the emulators).
- The program holds no emulator: no symbol of arkiosk::hil, umockdev or the in-process
  emulation (nm), and no ARKIOSK_* name it could read from the environment (the names
  are kept as strings where getenv would read them; the renderer's shader macros are
  not environment variables and are named below).
- Asked for the emulated camera, it refuses and says what to give instead.

usage: box_build_test.py ARKIOSK
"""
import re
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "lib"))
from checks import check, finish  # noqa: E402

# #define names the compositor hands to the GLSL compiler (host/render/src/compositor.cpp).
SHADER_MACROS = {"ARKIOSK_FORMAT", "ARKIOSK_SOFT", "ARKIOSK_TEXTURED", "ARKIOSK_FROM_DEPTH_BUFFER", "ARKIOSK_REAL_MODELS"}



def run(*args):
    return subprocess.run(list(args), capture_output=True, text=True, timeout=60)


def subcommands(help_text):
    """The verbs under 'Subcommands:' in CLI11's help."""
    names, inside = [], False
    for line in help_text.splitlines():
        if line.strip() == "Subcommands:":
            inside = True
            continue
        if inside:
            m = re.match(r"^  (\S+)\s", line)
            if not m:
                break
            names.append(m.group(1))
    return names


def main():
    if len(sys.argv) != 2:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    arkiosk = sys.argv[1]

    # Every verb's help, walked from the top.
    seen, todo, offending = [], [[]], []
    while todo:
        path = todo.pop()
        r = run(arkiosk, *path, "--help")
        if r.returncode != 0:
            check(f"`arkiosk {' '.join(path + ['--help'])}` runs", False, f"exit {r.returncode}: {r.stderr.strip()}")
            continue
        seen.append(" ".join(path) or "(top)")
        if "--test-" in r.stdout or "Test only" in r.stdout:
            offending.append(" ".join(path) or "(top)")
        todo.extend(path + [verb] for verb in subcommands(r.stdout))
    check(f"{len(seen)} help texts read, the verbs below run and calibrate included",
          len(seen) > 10 and "run" in seen and "calibrate field" in seen, ", ".join(seen))
    check("no verb offers a --test-* option or a 'Test only' group", not offending, ", ".join(offending))
    check("there is no demo verb (it drives the emulators)", "demo" not in seen)

    # No emulator in the program.
    nm = run("nm", "--demangle", "--defined-only", arkiosk)
    check("nm reads the program's symbols", nm.returncode == 0 and nm.stdout.count("\n") > 1000, nm.stderr.strip())
    emulation = sorted({line.split(" ", 2)[-1] for line in nm.stdout.splitlines()
                        if re.search(r"arkiosk::hil::|umockdev|add_demo_command", line)})
    check("no symbol of arkiosk::hil, umockdev or the demo", not emulation, "; ".join(emulation[:5]))
    weak = [l for l in nm.stdout.splitlines()
            if l.split(" ", 2)[-1].startswith("arkiosk::app::start_test_emulation(")]
    check("start_test_emulation is only the weak stand-in that says so",
          len(weak) == 1 and " W " in weak[0], "; ".join(weak))

    strings = run("strings", "-n", "8", arkiosk)
    names = sorted({s for s in strings.stdout.splitlines() if re.fullmatch(r"ARKIOSK_[A-Z0-9_]+", s)} - SHADER_MACROS)
    check("no ARKIOSK_* name the program could read from its environment", not names, ", ".join(names))
    check("and the tests' own ones are not in it at all",
          not any(n in strings.stdout for n in ("ARKIOSK_SCENES", "ARKIOSK_EMULATED_CAMERA", "ARKIOSK_EMULATE\n",
                                                 "ARKIOSK_TRAJECTORY_ORIGIN_NS")))

    # The emulated camera is refused, saying what to give.
    r = run(arkiosk, "camera", "grab", "--source", "emulated", "--out", "/nonexistent/x.png")
    check("the emulated camera is refused with exit 1", r.returncode == 1, f"exit {r.returncode}")
    check("saying the build has no emulated devices, and what to give",
          "camera source 'emulated': this arkiosk is a box build, without the emulated devices; give "
          "libcamera[:ID], file:PATH or shm:NAME" in r.stderr, r.stderr.strip()[-300:])

    return finish()


if __name__ == "__main__":
    sys.exit(main())
