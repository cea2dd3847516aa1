#!/usr/bin/python3
"""tests/ mirrors the source folders: a check that every test source sits where its code does.

A test of base/io lives in tests/base/io, of env/sim in tests/env/sim, of the armenv command in
tests/tools/armenv: every .cc/.h under tests/ must be in tests/F where F is one of the source
folders of scripts/tests/check_layers.py's LEVELS (the one list of source folders), or in one of
the folders sorted by kind rather than by code (BY_KIND). Every .cc must also be named in a
CMake list of its folder or above it, so a test that is never built is caught too.

  check_test_layout.py [ROOT]       check the tree at ROOT (default: this repository)
  check_test_layout.py --self-test  check that a misplaced, an unlisted and a loose test are caught

Exit 0 when clean; 1 with one line per offending file otherwise.
"""
import os
import re
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from check_layers import LEVELS  # noqa: E402

# folders of tests/ grouped by what they are, not by the code they exercise
BY_KIND = {
    "fuzz": "libFuzzer targets (scripts/tests.d/60-fuzz.sh)",
    "bench": "Google Benchmark programs, run by hand",
    "testdata": "input files the tests read",
    "package": "an out-of-tree consumer of the installed package",
    "scripts": "ctest entries for the scripts' checks (CMake only)",
}
SOURCES = (".h", ".cc", ".hpp", ".cpp")


def cmake_words(root, folder):
    """(root, folder relative to root) => the words of the CMake lists in folder, comments out."""
    words = set()
    full = os.path.join(root, folder)
    for name in sorted(os.listdir(full)):
        if name == "CMakeLists.txt" or name.endswith(".cmake"):
            with open(os.path.join(full, name), encoding="utf-8") as f:
                for line in f:
                    words.update(re.split(r"[\s()]+", line.split("#", 1)[0]))
    return words


def listed(root, path):
    """(root, tests/... .cc path) => whether a CMake list of its folder or above names it."""
    folder = os.path.dirname(path)
    while folder.startswith("tests"):
        if os.path.relpath(path, folder) in cmake_words(root, folder):
            return True
        folder = os.path.dirname(folder)
    return False


def check(root):
    """(repository root) => list of problems, one line each."""
    folders = {f for f, _, _ in LEVELS}
    problems = []
    tests = os.path.join(root, "tests")
    for dirpath, dirnames, filenames in os.walk(tests):
        dirnames.sort()
        rel_dir = os.path.relpath(dirpath, tests)
        top = rel_dir.split(os.sep)[0]
        if top == "testdata":
            continue
        for name in sorted(filenames):
            if not name.endswith(SOURCES):
                continue
            path = os.path.relpath(os.path.join(dirpath, name), root)
            if top not in BY_KIND and rel_dir not in folders:
                problems.append(
                    f"{path}: tests/{rel_dir if rel_dir != '.' else ''} mirrors no source folder "
                    "(put the test in tests/F for the folder F it tests, one of check_layers.py's "
                    "LEVELS)")
                continue
            if name.endswith((".cc", ".cpp")) and not listed(root, path):
                problems.append(f"{path}: named in no CMake list of tests/, so it never builds")
    return problems


def self_test():
    """The check catches what it must: run it on a small tree with known faults."""
    with tempfile.TemporaryDirectory() as root:
        files = {
            "tests/CMakeLists.txt": "add_subdirectory(env)\n",
            "tests/env/CMakeLists.txt":
                "armenv_add_test(a SOURCES sim/a_test.cc)\n"
                "armenv_add_test(m SOURCES misplaced_test.cc)\n"
                "# unlisted_test.cc is only in a comment\n",
            "tests/env/sim/a_test.cc": "",             # mirrors env/sim, listed: fine
            "tests/env/sim/util.h": "",                # a header beside its tests: fine
            "tests/env/sim/unlisted_test.cc": "",      # never built: caught
            "tests/env/misplaced_test.cc": "",         # env itself is no source folder: caught
            "tests/loose_test.cc": "",                 # at the top: caught
            "tests/env/sims/typo_test.cc": "",         # no such source folder: caught
            "tests/fuzz/f_fuzzer.cc": "",              # by kind, but unlisted: caught
            "tests/testdata/x.h": "",                  # data: ignored
        }
        for rel, text in files.items():
            os.makedirs(os.path.dirname(os.path.join(root, rel)), exist_ok=True)
            with open(os.path.join(root, rel), "w") as f:
                f.write(text)
        got = check(root)
        want = ["tests/env/sim/unlisted_test.cc:", "tests/env/misplaced_test.cc:",
                "tests/loose_test.cc:", "tests/env/sims/typo_test.cc:",
                "tests/fuzz/f_fuzzer.cc:"]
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
        print(f"{len(problems)} test file(s) out of place (see scripts/tests/check_test_layout.py)")
        return 1
    print("tests/ mirrors the source folders: every test source in place and built")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
