#!/usr/bin/python3
"""The held-out figure of `armenv sysid fit`: per joint, the recorded trajectory with the prior
spec's and the fitted spec's replays of the same actions (left), and each replay's error against
the recording (right, log scale).

    /usr/bin/python3 scripts/plot_sysid.py HELDOUT.csv -o FIGURE.png [--title TEXT]

HELDOUT.csv is what `armenv sysid fit --heldout ROLLOUT.h5 --heldout-csv HELDOUT.csv` writes:
a column `time`, then `recorded:J`, `prior:J` and `fitted:J` for each joint J. Needs
python3-matplotlib and python3-numpy. Bad input (a missing file, missing columns, rows of other
lengths, non-numbers): one line naming the file and what, exit 1, no figure written.
"""
import argparse
import os
import sys
import tempfile


def fail(message):
    print("plot_sysid.py: " + message, file=sys.stderr)
    sys.exit(1)


def read_csv(path):
    """(path) => (joint names, time (T), {kind: (T x nv)}) or fail() naming the problem"""
    import numpy as np
    if not os.path.isfile(path):
        fail("%s is not a regular file" % path)
    with open(path) as f:
        lines = f.read().splitlines()
    if len(lines) < 3:
        fail("%s: fewer than two rows of data" % path)
    header = lines[0].split(",")
    if header[0] != "time":
        fail("%s: line 1: the first column is '%s', not 'time'" % (path, header[0]))
    joints = [h.split(":", 1)[1] for h in header[1:] if h.startswith("recorded:")]
    if not joints:
        fail("%s: line 1: no recorded:JOINT columns" % path)
    columns = {}
    for kind in ("recorded", "prior", "fitted"):
        for j in joints:
            name = kind + ":" + j
            if name not in header:
                fail("%s: line 1: no column %s" % (path, name))
            columns[name] = header.index(name)
    rows = []
    for n, line in enumerate(lines[1:], start=2):
        cells = line.split(",")
        if len(cells) != len(header):
            fail("%s: line %d: %d values, the header has %d" % (path, n, len(cells), len(header)))
        try:
            rows.append([float(c) for c in cells])
        except ValueError:
            fail("%s: line %d: not a number" % (path, n))
    data = np.array(rows)
    if not np.isfinite(data).all():
        fail("%s: a value is not finite" % path)
    out = {kind: np.stack([data[:, columns[kind + ":" + j]] for j in joints], axis=1)
           for kind in ("recorded", "prior", "fitted")}
    return joints, data[:, 0], out


def rms(a):
    import numpy as np
    return np.sqrt((a ** 2).mean(axis=0))


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("csv", help="sysid fit --heldout-csv output")
    parser.add_argument("-o", "--out", required=True, help="the figure (.png)")
    parser.add_argument("--title", default="", help="a line above the panels")
    args = parser.parse_args()
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        import numpy as np
    except ImportError as e:
        fail("needs python3-matplotlib and python3-numpy (%s)" % e)
    out_dir = os.path.dirname(os.path.abspath(args.out))
    if not os.path.isdir(out_dir):
        fail("-o %s: its folder does not exist" % args.out)
    joints, t, q = read_csv(args.csv)
    nv = len(joints)
    err_prior = q["prior"] - q["recorded"]
    err_fitted = q["fitted"] - q["recorded"]
    rp, rf = rms(err_prior), rms(err_fitted)
    fig, axes = plt.subplots(nv, 2, figsize=(11, 1.9 * nv + 0.8), sharex=True, squeeze=False)
    floor = 1e-9  # rad: errors below are drawn at the floor of the log axis
    for k, name in enumerate(joints):
        a, b = axes[k]
        a.plot(t, q["recorded"][:, k], color="black", lw=2.2, label="recorded (held out)")
        a.plot(t, q["prior"][:, k], color="tab:red", lw=1.0, label="prior spec")
        a.plot(t, q["fitted"][:, k], color="tab:blue", lw=1.0, ls="--", label="fitted spec")
        a.set_ylabel("%s\nqpos, rad" % name, fontsize=8)
        b.semilogy(t, np.maximum(np.abs(err_prior[:, k]), floor), color="tab:red", lw=0.8,
                   label="prior: RMS %.2g rad" % rp[k])
        b.semilogy(t, np.maximum(np.abs(err_fitted[:, k]), floor), color="tab:blue", lw=0.8,
                   label="fitted: RMS %.2g rad" % rf[k])
        b.set_ylabel("|error|, rad", fontsize=8)
        b.legend(fontsize=7, loc="lower right")
        for ax in (a, b):
            ax.tick_params(labelsize=7)
            ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=7, loc="best")
    axes[-1][0].set_xlabel("time, s")
    axes[-1][1].set_xlabel("time, s")
    title = args.title or "held-out replay: prior vs fitted spec"
    overall = np.linalg.norm(rp) / max(np.linalg.norm(rf), 1e-300)
    fig.suptitle("%s (qpos RMS over the joints %.2g -> %.2g rad, %.0fx)"
                 % (title, np.linalg.norm(rp), np.linalg.norm(rf), overall), fontsize=9)
    fig.tight_layout()
    # written beside the target and renamed over it: no partial figure
    fd, temp = tempfile.mkstemp(suffix=".png", dir=out_dir)
    os.close(fd)
    try:
        fig.savefig(temp, dpi=110)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(temp, 0o666 & ~umask)  # mkstemp's 0600 is not what a figure wants
        os.replace(temp, args.out)
    finally:
        if os.path.exists(temp):
            os.remove(temp)
    print("wrote %s: %d joints, %d steps; qpos RMS prior %s, fitted %s rad"
          % (args.out, nv, len(t), " ".join("%.3g" % v for v in rp),
             " ".join("%.3g" % v for v in rf)))


if __name__ == "__main__":
    main()
