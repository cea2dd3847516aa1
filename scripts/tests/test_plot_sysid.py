"""scripts/plot_sysid.py: the held-out figure of `armenv sysid fit --heldout-csv` (one PNG, its
RMS figures printed), and one clear error for a CSV that is not one (naming file and line), with
no figure written."""
import os
import subprocess
import sys

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPT = os.path.join(os.path.dirname(HERE), "plot_sysid.py")

pytest.importorskip("matplotlib", reason="python3-matplotlib not installed")
pytest.importorskip("numpy", reason="python3-numpy not installed")


def run(*args):
    p = subprocess.run([sys.executable, SCRIPT, *args], capture_output=True, text=True,
                       timeout=120)
    return p.returncode, p.stdout, p.stderr


def heldout_csv(path, joints=("j1", "j2"), steps=50):
    header = ["time"] + ["%s:%s" % (k, j) for k in ("recorded", "prior", "fitted") for j in joints]
    lines = [",".join(header)]
    for t in range(steps):
        rec = [0.1 * t * (k + 1) for k in range(len(joints))]
        prior = [r + 0.01 for r in rec]
        fitted = [r + 0.0001 for r in rec]
        lines.append(",".join("%g" % v for v in [0.001 * t] + rec + prior + fitted))
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def test_one_png_with_the_rms_of_each_replay(tmp_path):
    out = str(tmp_path / "f.png")
    rc, stdout, stderr = run(heldout_csv(tmp_path / "h.csv"), "-o", out)
    assert rc == 0, stderr
    assert "wrote %s: 2 joints, 50 steps" % out in stdout
    # the prior is 0.01 rad off, the fitted spec 1e-4 rad
    assert "prior 0.01 0.01, fitted 0.0001 0.0001 rad" in stdout, stdout
    with open(out, "rb") as f:
        assert f.read(8) == b"\x89PNG\r\n\x1a\n"


def test_bad_input_is_one_line_and_no_figure(tmp_path):
    out = str(tmp_path / "x.png")
    good = heldout_csv(tmp_path / "g.csv")
    text = open(good).read().splitlines()
    cases = {
        "missing.csv": (None, "is not a regular file"),
        "header.csv": ("steps,a\n1,2\n3,4\n", "line 1: the first column is 'steps'"),
        "column.csv": ("\n".join([text[0].replace("fitted:j2", "other")] + text[1:]),
                       "line 1: no column fitted:j2"),
        "short.csv": ("\n".join(text[:5] + ["0.1,2"] + text[6:]), "line 6: 2 values"),
        "word.csv": ("\n".join(text[:3] + [text[3].replace("0.", "x.", 1)] + text[4:]),
                     "line 4: not a number"),
    }
    for name, (content, message) in cases.items():
        path = tmp_path / name
        if content is not None:
            path.write_text(content)
        rc, stdout, stderr = run(str(path), "-o", out)
        assert rc == 1, (name, stderr)
        assert name in stderr and message in stderr, (name, stderr)
        assert stderr.count("\n") == 1 and "Traceback" not in stderr, stderr
        assert not os.path.exists(out)
