#!/usr/bin/python3
"""The layers of armenv's source folders, and a check that no folder includes one above it.

Every source folder has a level; a file may include headers of its own folder and of folders
on a strictly lower level, never of its level's neighbours or above (so the include graph of the
folders is acyclic by construction). A folder that is not in LEVELS is an error too: a new folder
has to be placed before it builds on anything.

  check_layers.py [ROOT]       check the tree at ROOT (default: this repository)
  check_layers.py --self-test  check that an upward, a sideways and an unplaced include are caught

Exit 0 when clean; 1 with one line per offending include (FILE:LINE: ...) otherwise.
"""
import os
import re
import sys
import tempfile

# (folder, level, what it is): docs/layout.md "Layers" shows the same picture
LEVELS = [
    ("base/io", 0, "the one input-file reader and YAML loader, shortest round-trip number text"),
    ("base/kinematics", 0, "DH transforms, FK, Jacobians (Eigen only)"),
    ("base/vocab", 0, "the shared vocabulary: StatusCode, ActionMode, JointType, FNV-1a"),
    ("base/urdf", 0, "urdfdom parsing with its console_bridge log captured (one mutex)"),
    ("base/mujoco", 1, "MuJoCo handles, error/warning handlers, version check"),
    ("mjcf/controllers", 2, "ros_control gains YAML"),
    ("mjcf/model", 2, "robot spec -> mass properties -> URDF"),
    ("mjcf/convert", 3, "URDF -> MJCF"),
    ("env/dynamics", 4, "rigid-body dynamics (Eigen only; URDF loading in its own target)"),
    ("env/render", 4, "headless EGL rendering"),
    ("env/sim", 5, "PID, arm model, env, batch, rollouts"),
    ("env/tune", 6, "step metrics, Ziegler-Nichols, refinement"),
    ("env/net", 6, "LCM protocol, server, C++ client"),
    ("env/sysid", 6, "system identification: excitation, fit, replay of the fitted model"),
    ("tools/common", 7, "flag parsing shared by the commands"),
    ("tools/armenv", 8, "the armenv command"),
    ("tools/urdf2mjcf", 8, "the urdf2mjcf command"),
    ("tools/python", 8, "the Python module armenv (pybind11 over the server's backend)"),
    ("include/armenv", 9, "the public headers <armenv/NAME.h>, one per library, for users"),
]
SOURCE_ROOTS = ("base", "mjcf", "env", "tools", "include")
# an include of a public header, <armenv/NAME.h> or "armenv/NAME.h", is one of include/armenv
PUBLIC_PREFIX = "armenv/"
PUBLIC_INCLUDE = re.compile(r'^\s*#\s*include\s+[<"](armenv/[^">]+)[">]')
INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"')


def folder_of(path):
    """(path relative to the root) => the LEVELS folder it belongs to, or None."""
    best = None
    for folder, _, _ in LEVELS:
        if path == folder or path.startswith(folder + "/"):
            if best is None or len(folder) > len(best):
                best = folder
    return best


def check(root):
    """(repository root) => list of problems, one line each."""
    level = {f: n for f, n, _ in LEVELS}
    problems = []
    for top in SOURCE_ROOTS:
        for dirpath, dirnames, filenames in os.walk(os.path.join(root, top)):
            dirnames.sort()
            for name in sorted(filenames):
                if not name.endswith((".h", ".cc", ".hpp", ".cpp")):
                    continue
                path = os.path.relpath(os.path.join(dirpath, name), root)
                src = folder_of(path)
                if src is None:
                    problems.append(f"{path}:1: folder {os.path.dirname(path)} has no level "
                                    "(add it to LEVELS in scripts/tests/check_layers.py)")
                    continue
                with open(os.path.join(root, path), encoding="utf-8", errors="replace") as f:
                    for lineno, line in enumerate(f, 1):
                        m = INCLUDE.match(line) or PUBLIC_INCLUDE.match(line)
                        if not m:
                            continue
                        inc = m.group(1)
                        if inc.startswith(PUBLIC_PREFIX):
                            inc = "include/" + inc
                        if inc.split("/")[0] == "tests":
                            problems.append(f"{path}:{lineno}: includes the tests ({inc})")
                            continue
                        if inc.split("/")[0] not in SOURCE_ROOTS:
                            continue  # generated LCM types, system headers in quotes
                        dst = folder_of(inc)
                        if dst is None:
                            problems.append(f"{path}:{lineno}: includes {inc}, "
                                            "which is in no layer")
                        elif dst != src and level[dst] >= level[src]:
                            where = "above" if level[dst] > level[src] else "beside"
                            problems.append(
                                f"{path}:{lineno}: {src} (level {level[src]}) includes {inc} "
                                f"of {dst} (level {level[dst]}), {where} it")
    return problems


def self_test():
    """The check catches what it must: run it on a small tree with known faults."""
    with tempfile.TemporaryDirectory() as root:
        files = {
            "base/io/a.h": '#include "base/io/b.h"\n',                # same folder: fine
            "base/io/b.h": '#include <vector>\n',
            "base/mujoco/m.cc": '#include "base/io/a.h"\n',           # below: fine
            "mjcf/model/s.cc": '#include "env/sim/env.h"\n',          # above: caught
            "env/tune/t.cc": '#include "env/net/client.h"\n',         # beside: caught
            "env/newthing/x.cc": '#include "base/io/a.h"\n',          # unplaced: caught
            "env/sim/e.cc": '#include "tests/helpers.h"\n',           # tests: caught
            "env/sim/p.cc": '#include <armenv/sim.h>\n',             # public header: caught
            "include/armenv/sim.h": '#include "env/sim/e.h"\n',      # public header: fine
        }
        for rel, text in files.items():
            os.makedirs(os.path.dirname(os.path.join(root, rel)), exist_ok=True)
            with open(os.path.join(root, rel), "w") as f:
                f.write(text)
        got = check(root)
        want = ["mjcf/model/s.cc:1:", "env/tune/t.cc:1:", "env/newthing/x.cc:1:",
                "env/sim/e.cc:1:", "env/sim/p.cc:1:"]
        missing = [w for w in want if not any(p.startswith(w) for p in got)]
        extra = [p for p in got if not any(p.startswith(w) for w in want)]
        if missing or extra or len(got) != len(want):
            print("self-test failed: missing", missing, "unexpected", extra)
            return 1
    print(f"self-test passed: {len(want)} faults caught, clean files accepted")
    return 0


def main(argv):
    if argv[1:] == ["--self-test"]:
        return self_test()
    root = argv[1] if len(argv) > 1 else os.path.dirname(os.path.dirname(os.path.dirname(
        os.path.abspath(__file__))))
    problems = check(root)
    for p in problems:
        print(p)
    if problems:
        print(f"{len(problems)} include(s) break the layers (see scripts/tests/check_layers.py)")
        return 1
    print(f"layers clean: {len(LEVELS)} folders, no include goes up or sideways")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
