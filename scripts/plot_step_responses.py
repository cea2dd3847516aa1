#!/usr/bin/python3
"""The Cartesian modes' step responses in one figure: the tool's distance from a point 1 cm away
against control steps, one panel per gains, one line per mode and axis, from the CSV that
`cartesian_bench --csv FILE` writes (columns arm,gains,mode,axis,step,mm).

    build/bin/cartesian_bench --csv responses.csv --benchmark_filter=NONE
    scripts/plot_step_responses.py responses.csv --out scripts/figures/cartesian_step_responses.png
"""
import argparse
import csv
import sys

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    sys.exit("plot_step_responses: python3-matplotlib missing (run with /usr/bin/python3)")


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("csv")
    p.add_argument("--out", required=True)
    p.add_argument("--arm", default="paper_arm5.xml", help="the arm to plot")
    args = p.parse_args()
    curves = {}
    try:
        with open(args.csv, newline="") as f:
            rows = list(csv.reader(f))
    except OSError as e:
        sys.exit("plot_step_responses: %s: %s" % (args.csv, e.strerror or e))
    if not rows or rows[0] != ["arm", "gains", "mode", "axis", "step", "mm"]:
        sys.exit("plot_step_responses: %s:1: not a cartesian_bench --csv file" % args.csv)
    for i, r in enumerate(rows[1:], start=2):
        if len(r) != 6:
            sys.exit("plot_step_responses: %s:%d: %d fields, expected 6" % (args.csv, i, len(r)))
        if r[0] != args.arm:
            continue
        try:
            curves.setdefault(r[1], {}).setdefault((r[2], r[3]), []).append(
                (int(r[4]), float(r[5])))
        except ValueError as e:
            sys.exit("plot_step_responses: %s:%d: %s" % (args.csv, i, e))
    if not curves:
        sys.exit("plot_step_responses: %s: no rows of %s" % (args.csv, args.arm))
    titles = {"tuned": "tuned gains (ppo_reach_controllers.yaml)", "mjcf": "the paper's gains",
              "tuned+ref": "tuned gains, ik_bandwidth 25",
              "mjcf+ref": "the paper's gains, ik_bandwidth 25"}
    cols = min(2, len(curves))
    rows_n = (len(curves) + cols - 1) // cols
    fig, axes = plt.subplots(rows_n, cols, figsize=(6 * cols, 4.2 * rows_n), sharey=True,
                             squeeze=False)
    order = sorted(curves.items(), key=lambda kv: (kv[0].endswith("+ref"), kv[0] != "tuned"))
    for ax, (gains, lines) in zip(axes.flat, order):
        for (mode, axis), pts in sorted(lines.items()):
            pts.sort()
            ax.plot([0] + [s for s, _ in pts], [10.0] + [d for _, d in pts],
                    label="%s %s" % (mode, axis),
                    linestyle="-" if mode == "ee_delta_pos" else
                    "--" if mode == "ee_delta_cyl" else "-." if mode == "ee_pos" else ":")
        ax.axhline(1.0, color="grey", linewidth=0.8)
        ax.axvline(10, color="grey", linewidth=0.8)
        ax.set_title("%s, %s" % (args.arm, titles.get(gains, gains)), fontsize=10)
        ax.set_xlabel("control steps (25 Hz)")
        ax.grid(alpha=0.3)
    for row in axes:
        row[0].set_ylabel("distance to the goal, mm")
    axes[0][-1].legend(fontsize=7, ncol=3)
    fig.tight_layout()
    fig.savefig(args.out, dpi=90)
    print("plot_step_responses: wrote %s" % args.out)


if __name__ == "__main__":
    main()
