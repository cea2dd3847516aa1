"""scripts/tests/run_stages.sh, the stage runner of scripts/test.sh: a stage that exits 77 is
reported as skipped in the summary line (and fails under ARMENV_CI=1), a failing stage stops the
run, a stage that leaves a process running fails the run and the process is killed; and the real
stages of scripts/tests.d exit 77, saying why, when what they need is missing."""
import os
import shutil
import subprocess
import sys
import time

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
RUNNER = os.path.join(ROOT, "scripts", "tests", "run_stages.sh")
STAGES = os.path.join(ROOT, "scripts", "tests.d")


def run(stage_dir, ci=False):
    env = dict(os.environ)
    env.pop("ARMENV_CI", None)
    if ci:
        env["ARMENV_CI"] = "1"
    return subprocess.run(["sh", RUNNER, str(stage_dir)], capture_output=True, text=True,
                          env=env, timeout=120)


def stages(tmp_path, **bodies):
    """(name=shell text, ...) => a folder of stages NAME.sh (underscores become dashes)"""
    d = tmp_path / "stages"
    d.mkdir()
    for name, body in bodies.items():
        (d / (name.replace("_", "-") + ".sh")).write_text("set -eu\n" + body)
    return d


SKIP = ('echo "$1: skipped: no namespaces here"\n'
        'echo "no namespaces here" > "$ARMENV_STAGE_SKIP_FILE"\n'
        'exit 77\n')


def test_passing_stages_print_all_tests_passed(tmp_path):
    r = run(stages(tmp_path, s10_a="echo a ran\n", s20_b="true\n"))
    assert r.returncode == 0, r.stdout + r.stderr
    assert r.stdout.splitlines()[-1] == "test.sh: all tests passed"
    assert "== s10-a.sh" in r.stdout and "a ran" in r.stdout and "== s20-b.sh" in r.stdout


def test_a_skipped_stage_is_reported_and_fails_under_ci(tmp_path):
    d = stages(tmp_path, s10_a="true\n", s45_hosts=SKIP.replace("$1", "hosts"),
               s50_c="exit 77\n")
    r = run(d)
    assert r.returncode == 0, r.stdout + r.stderr
    assert r.stdout.splitlines()[-1] == ("test.sh: all tests passed (skipped: s45-hosts: no "
                                         "namespaces here; s50-c: no reason given)")
    r = run(d, ci=True)
    assert r.returncode == 1, r.stdout + r.stderr
    last = r.stdout.splitlines()[-1]
    assert last.startswith("test.sh: FAILED: stages skipped under CI"), last
    assert "s45-hosts: no namespaces here" in last


def test_a_failing_stage_stops_the_run(tmp_path):
    r = run(stages(tmp_path, s10_a="exit 3\n", s20_b="echo b ran\n"))
    assert r.returncode == 1
    assert r.stdout.splitlines()[-1] == "test.sh: s10-a FAILED (exit 3)"
    assert "b ran" not in r.stdout


def alive(pid):
    try:
        with open("/proc/%d/stat" % pid) as f:
            return f.read().split()[2] != "Z"
    except FileNotFoundError:
        return False


def test_a_stage_that_leaves_a_process_running_fails_and_the_process_is_killed(tmp_path):
    pid_file = tmp_path / "pid"
    # the orphan: a sleep of an hour, detached from the stage's output
    r = run(stages(tmp_path, s45_hosts="sleep 3600 > /dev/null 2>&1 &\necho $! > %s\n" % pid_file,
                   s50_c="echo c ran\n"))
    pid = int(pid_file.read_text())
    try:
        assert r.returncode == 1, r.stdout + r.stderr
        last = r.stdout.splitlines()[-1]
        expected = "test.sh: s45-hosts left processes running (%d sleep 3600" % pid
        assert last.startswith(expected), last
        assert "c ran" not in r.stdout
        # killed: gone (or a zombie of whoever adopted it) within a bounded wait
        for _ in range(100):
            if not alive(pid):
                break
            time.sleep(0.05)
        assert not alive(pid)
    finally:
        if alive(pid):
            os.kill(pid, 9)


@pytest.mark.parametrize("stage,needs,reason", [
    ("05-install-list.sh", "dpkg", "dpkg not found (not a Debian system)"),
    ("40-net.sh", "unshare", "unshare not installed (util-linux)"),
    ("45-hosts.sh", "unshare", "unshare not installed (util-linux, iproute2)"),
    ("60-fuzz.sh", "clang++", "clang++ not installed (apt-get install clang)"),
])
def test_the_real_stages_skip_with_77_and_a_reason(tmp_path, stage, needs, reason):
    """Each stage on a PATH without what it needs: exit 77, the reason in the skip file (they
    exited 0 before, so test.sh printed "all tests passed" over a stage that never ran)."""
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    for tool in ("dirname", "cat", "mktemp", "rm"):
        path = shutil.which(tool)
        if path:
            os.symlink(path, bin_dir / tool)
    assert not (bin_dir / needs).exists()
    skip_file = tmp_path / "skip"
    env = {"PATH": str(bin_dir), "ARMENV_STAGE_SKIP_FILE": str(skip_file),
           "ARMENV_BUILD_DIR": str(tmp_path / "no-build")}
    r = subprocess.run(["/bin/sh", os.path.join(STAGES, stage)], capture_output=True, text=True,
                       env=env, timeout=60)
    assert r.returncode == 77, (r.returncode, r.stdout, r.stderr)
    assert skip_file.read_text().strip() == reason
    assert "skipped: " + reason in r.stdout


if __name__ == "__main__":
    sys.exit(pytest.main([__file__, "-q"]))
