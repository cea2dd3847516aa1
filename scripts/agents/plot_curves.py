#!/usr/bin/python3
"""Learning curves of several ppo_reach.py runs in one figure: the success rate (and the mean
episodic return) against env steps, one line per run, from each run's ppo_reach_curve.csv.

    plot_curves.py --out seeds.png "seed 1=OUT1/ppo_reach_curve.csv" "seed 2=OUT2/..." ...

A label may end in "|dashed" to draw that run dashed (e.g. the runs of an older default).
"""
import argparse
import csv
import sys


def read_curve(path):
    """(csv path) => (steps, returns, successes); SystemExit naming the file and line when it is
    not a ppo_reach curve."""
    try:
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
    except OSError as e:
        raise SystemExit("plot_curves: %s: %s" % (path, e.strerror or e))
    # ppo_reach.py's curve, or ppo_standard.py's (the same columns without the episode count)
    header = ["env_steps", "mean_return", "success_rate", "episodes"]
    if not rows or rows[0] not in (header, header[:3]):
        raise SystemExit("plot_curves: %s:1: not a ppo_reach curve (expected the header %s)"
                         % (path, ",".join(header)))
    width = len(rows[0])
    steps, returns, successes = [], [], []
    for i, r in enumerate(rows[1:], start=2):
        try:
            if len(r) != width:
                raise ValueError("%d fields" % len(r))
            steps.append(int(r[0]))
            returns.append(float(r[1]))
            successes.append(float(r[2]))
        except ValueError as e:
            raise SystemExit("plot_curves: %s:%d: bad row (%s)" % (path, i, e))
    if not steps:
        raise SystemExit("plot_curves: %s: no rows" % path)
    return steps, returns, successes


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("runs", nargs="+", metavar="LABEL=CSV")
    p.add_argument("--out", required=True, help="the PNG to write")
    p.add_argument("--title", default="PPO on armenv reach (paper arm), success on sampled "
                   "actions")
    args = p.parse_args(argv)
    runs = []
    for spec in args.runs:
        label, sep, path = spec.partition("=")
        if not sep or not label or not path:
            p.error("each run is LABEL=CSV, got '%s'" % spec)
        dashed = label.endswith("|dashed")
        runs.append((label[:-len("|dashed")] if dashed else label, dashed, read_curve(path)))
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (a, b) = plt.subplots(2, 1, figsize=(7.5, 6.5), sharex=True)
    for label, dashed, (steps, returns, successes) in runs:
        ls = "--" if dashed else "-"
        line, = b.plot(steps, successes, ls=ls, lw=1.4, label=label)
        a.plot(steps, returns, ls=ls, lw=1.2, color=line.get_color())
    b.axhline(0.9, color="gray", ls=":", lw=1)
    b.set_ylim(-0.02, 1.02)
    b.set_ylabel("success rate\n(last 100 episodes)")
    b.set_xlabel("env steps")
    b.grid(alpha=0.3)
    b.legend(fontsize=8, loc="lower right")
    a.set_ylabel("episodic return\n(last 100 episodes)")
    a.grid(alpha=0.3)
    fig.suptitle(args.title, fontsize=10)
    fig.tight_layout()
    try:
        fig.savefig(args.out, dpi=110)
    except OSError as e:
        raise SystemExit("plot_curves: %s: %s" % (args.out, e.strerror or e))
    print("plot_curves: wrote %s (%d runs)" % (args.out, len(runs)))


if __name__ == "__main__":
    sys.exit(main())
