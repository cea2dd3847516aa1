#!/usr/bin/python3
"""The fuzz seeds in tests/fuzz/seeds, written from the committed inputs they start from.

Each fuzzer starts from the files the project itself reads: every committed URDF (test data,
the bad cases, the dynamics arms, the paper arm) for urdf_convert_fuzzer, behind its options
byte (0: every option off); every robot spec for spec_fuzzer; every controllers YAML and env
config for controllers_yaml_fuzzer. A seed is its source's bytes, so it cannot drift from the
model it was taken from: this script writes them (scripts/regen_models.sh runs it after the
models) and ctest's fuzz_seeds_test checks them. The few hand-written seeds (HAND) cover what
no committed file does; they are kept as they are and only checked to exist.

  regen_fuzz_seeds.py [ROOT]             write the seeds (removing stale generated ones)
  regen_fuzz_seeds.py --check [ROOT]     exit 1, naming each, if a seed differs, is missing or
                                         is neither generated nor hand-written
  regen_fuzz_seeds.py --self-test        check that a drifted, a missing and a stray seed are caught
"""
import glob
import os
import shutil
import sys
import tempfile

# (seed folder, source glob relative to the root, bytes before the source, seed name prefix)
SOURCES = [
    ("urdf", "tests/testdata/*.urdf", b"\0", ""),
    ("urdf", "tests/testdata/bad/*.urdf", b"\0", ""),
    ("urdf", "tests/testdata/dynamics/*.urdf", b"\0", "dynamics_"),
    ("urdf", "mjcf/models/*.urdf", b"\0", ""),
    ("spec", "mjcf/models/*.yaml", b"", ""),  # minus the controllers (EXCLUDE)
    ("controllers_yaml", "mjcf/models/*_controllers.yaml", b"", ""),
    ("controllers_yaml", "tests/testdata/*_controllers.yaml", b"", ""),
    ("controllers_yaml", "scripts/agents/*.yaml", b"", ""),  # controllers and env configs
]
# sources a glob above matches that belong to another fuzzer
EXCLUDE = {("spec", "mjcf/models/*_controllers.yaml")}
# hand-written seeds, for what no committed file covers
HAND = {
    "spec/small.yaml": "a two-joint spec in flow style with a prismatic joint and a reference",
    "controllers_yaml/config.yaml": "an env config with a track task and its steps",
    # spec documents as a server writes them (net_spec_document_test checks each one reads back
    # to its own bytes)
    "spec_document/toy.yaml": "the protocol tests' toy backend's spec document",
    "spec_document/paper_arm5_reach.yaml": "the paper arm's reach env's spec document, with goals",
    "spec_document/env_arm5_scene.yaml": "a scene arm's spec document: object fields and options",
}
SEEDS = "tests/fuzz/seeds"


def wanted(root):
    """(root) => {seed path relative to root: bytes} for every generated seed."""
    out = {}
    for folder, pattern, prefix, name_prefix in SOURCES:
        excluded = set()
        for f, p in EXCLUDE:
            if f == folder:
                excluded |= set(glob.glob(os.path.join(root, p)))
        for src in sorted(glob.glob(os.path.join(root, pattern))):
            if src in excluded:
                continue
            seed = os.path.join(SEEDS, folder, name_prefix + os.path.basename(src))
            if seed in out:
                raise SystemExit(f"regen_fuzz_seeds: two sources for {seed}")
            with open(src, "rb") as f:
                out[seed] = prefix + f.read()
    return out


def present(root):
    """(root) => the seed files there, relative to root."""
    return {os.path.relpath(p, root)
            for p in glob.glob(os.path.join(root, SEEDS, "*", "*")) if os.path.isfile(p)}


def check(root):
    """(root) => problems, one line each."""
    want = wanted(root)
    problems = []
    for seed, data in sorted(want.items()):
        path = os.path.join(root, seed)
        if not os.path.exists(path):
            problems.append(f"{seed}: missing (scripts/regen_fuzz_seeds.py writes it)")
            continue
        with open(path, "rb") as f:
            if f.read() != data:
                problems.append(f"{seed}: differs from its source (drifted; rerun "
                                "scripts/regen_fuzz_seeds.py)")
    for seed in sorted(present(root) - set(want)):
        if seed[len(SEEDS) + 1:] not in HAND:
            problems.append(f"{seed}: neither generated from a committed file nor in HAND")
    for hand in sorted(HAND):
        if not os.path.exists(os.path.join(root, SEEDS, hand)):
            problems.append(f"{SEEDS}/{hand}: hand-written seed missing")
    return problems


def write(root):
    want = wanted(root)
    for seed in sorted(present(root) - set(want)):
        if seed[len(SEEDS) + 1:] not in HAND:
            os.remove(os.path.join(root, seed))
            print(f"regen_fuzz_seeds: removed {seed}")
    for seed, data in sorted(want.items()):
        path = os.path.join(root, seed)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        old = None
        if os.path.exists(path):
            with open(path, "rb") as f:
                old = f.read()
        if old != data:
            with open(path, "wb") as f:
                f.write(data)
            print(f"regen_fuzz_seeds: wrote {seed}")
    print(f"regen_fuzz_seeds: {len(want)} generated seeds, {len(HAND)} hand-written")


def self_test():
    """The check catches what it must, on a copy of this tree's sources and seeds."""
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    with tempfile.TemporaryDirectory() as root:
        for rel in ["tests/testdata", "mjcf/models", "scripts/agents", SEEDS]:
            shutil.copytree(os.path.join(here, rel), os.path.join(root, rel))
        write(root)
        if check(root):
            print("self-test failed: a fresh write does not check clean:", check(root))
            return 1
        drifted = os.path.join(root, SEEDS, "urdf", "paper_arm5.urdf")
        with open(drifted, "ab") as f:
            f.write(b"<!-- edited -->\n")
        os.remove(os.path.join(root, SEEDS, "spec", "paper_arm5.yaml"))
        with open(os.path.join(root, SEEDS, "controllers_yaml", "stray.yaml"), "w") as f:
            f.write("x: 1\n")
        got = check(root)
        want = [f"{SEEDS}/controllers_yaml/stray.yaml:", f"{SEEDS}/spec/paper_arm5.yaml:",
                f"{SEEDS}/urdf/paper_arm5.urdf:"]
        if sorted(p.split(" ")[0] for p in got) != sorted(want):
            print("self-test failed: expected", want, "got", got)
            return 1
    print(f"self-test passed: {len(want)} faults caught, a fresh write checks clean")
    return 0


def main(argv):
    args = argv[1:]
    if args == ["--self-test"]:
        return self_test()
    checking = "--check" in args
    args = [a for a in args if a != "--check"]
    root = args[0] if args else os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    if not checking:
        write(root)
        return 0
    problems = check(root)
    for p in problems:
        print(p)
    if problems:
        print(f"{len(problems)} fuzz seed problem(s) (see scripts/regen_fuzz_seeds.py)")
        return 1
    print(f"fuzz seeds match their sources: {len(wanted(root))} generated, {len(HAND)} hand-written")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
