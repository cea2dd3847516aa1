"""scripts/agents/plot_curves.py: several runs' curves in one PNG, and one clear error for a file
that is not a ppo_reach curve (naming the file and line)."""
import os
import subprocess
import sys

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPT = os.path.join(os.path.dirname(HERE), "agents", "plot_curves.py")
HEADER = "env_steps,mean_return,success_rate,episodes\n"

pytest.importorskip("matplotlib", reason="python3-matplotlib not installed")


def run(*args):
    p = subprocess.run([sys.executable, SCRIPT, *args], capture_output=True, text=True,
                       timeout=120)
    return p.returncode, p.stdout + p.stderr


def write(path, text):
    path.write_text(text)
    return str(path)


def test_two_runs_make_one_png(tmp_path):
    a = write(tmp_path / "a.csv", HEADER + "2048,-600.5,0.0,8\n4096,-300.25,0.5,20\n")
    b = write(tmp_path / "b.csv", HEADER + "2048,-610,0.0,8\n4096,-400,0.25,18\n")
    out = str(tmp_path / "c.png")
    rc, log = run("--out", out, "seed 1=" + a, "old, seed 1|dashed=" + b)
    assert rc == 0, log
    assert "wrote %s (2 runs)" % out in log
    with open(out, "rb") as f:
        assert f.read(8) == b"\x89PNG\r\n\x1a\n"


def test_bad_input_is_one_error_naming_file_and_line(tmp_path):
    out = str(tmp_path / "x.png")
    rc, log = run("--out", out, "a=" + write(tmp_path / "h.csv", "steps,return\n1,2\n"))
    assert rc != 0 and "h.csv:1: not a ppo_reach curve" in log, log
    rc, log = run("--out", out, "a=" + write(tmp_path / "r.csv", HEADER + "2048,-1,0,1\nx,1,2,3\n"))
    assert rc != 0 and "r.csv:3: bad row" in log, log
    rc, log = run("--out", out, "a=" + str(tmp_path / "missing.csv"))
    assert rc != 0 and "missing.csv" in log, log
    rc, log = run("--out", out, "no-equals-sign")
    assert rc == 2 and "LABEL=CSV" in log, log
    assert not os.path.exists(out)


def test_ppo_standards_curve_without_episode_counts_plots(tmp_path):
    # scripts/agents/ppo_standard.py writes the same columns without the episode count
    a = write(tmp_path / "s.csv", "env_steps,mean_return,success_rate\n2048,-500,0.0\n"
              "4096,-100,0.5\n")
    out = str(tmp_path / "s.png")
    rc, log = run("--out", out, "seed 1=" + a)
    assert rc == 0 and "wrote %s (1 runs)" % out in log, log
    rc, log = run("--out", out, "a=" + write(tmp_path / "t.csv",
                                             "env_steps,mean_return,success_rate\n2048,-5\n"))
    assert rc != 0 and "t.csv:2: bad row (2 fields)" in log and "Traceback" not in log, log


STEP_SCRIPT = os.path.join(os.path.dirname(HERE), "plot_step_responses.py")


def test_step_responses_plot_and_bad_input_is_one_line(tmp_path):
    rows = ["arm,gains,mode,axis,step,mm"]
    for gains in ("tuned", "mjcf"):
        for s in range(1, 6):
            rows.append("paper_arm5.xml,%s,ee_delta_pos,dx,%d,%.3f" % (gains, s, 10.0 / s))
    good = write(tmp_path / "r.csv", "\n".join(rows) + "\n")
    out = str(tmp_path / "r.png")
    p = subprocess.run([sys.executable, STEP_SCRIPT, good, "--out", out], capture_output=True,
                       text=True, timeout=120)
    assert p.returncode == 0, p.stdout + p.stderr
    with open(out, "rb") as f:
        assert f.read(8) == b"\x89PNG\r\n\x1a\n"
    bad = write(tmp_path / "b.csv", "arm,gains,mode,axis,step,mm\npaper_arm5.xml,tuned,x\n")
    p = subprocess.run([sys.executable, STEP_SCRIPT, bad, "--out", out], capture_output=True,
                       text=True, timeout=120)
    assert p.returncode != 0 and "b.csv:2: 3 fields, expected 6" in p.stderr, p.stderr
