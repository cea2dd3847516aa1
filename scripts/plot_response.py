#!/usr/bin/python3
"""Draw the paper's Charts 1-5 from `armenv curves` output: one chart per joint with its four
signals (command, position, error, control), written as PNG and SVG.

usage: scripts/plot_response.py CURVES_DIR [--out DIR] [--joints a,b,...] [--title-prefix TEXT]

Each JOINT.csv (time,command,position,error,control) becomes OUT/JOINT.png and OUT/JOINT.svg.
The top panel holds command, position and error (rad or m); the bottom panel the control
(N·m or N), which has a different scale; both share the time axis.
Exit codes: 0 ok, 1 invalid input (names the file and line), 2 usage.
"""
import argparse
import csv
import os
import sys

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:  # pragma: no cover - depends on the machine
    sys.stderr.write("plot_response.py: needs python3-matplotlib (apt-get install "
                     "python3-matplotlib) and /usr/bin/python3\n")
    sys.exit(1)

COLUMNS = ["time", "command", "position", "error", "control"]


class InputError(Exception):
    pass


def read_curve(path):
    """(CSV path) => dict column -> list of floats; raises InputError naming file and line"""
    with open(path, newline="", encoding="utf-8") as f:
        rows = csv.reader(f)
        header = next(rows, None)
        if header != COLUMNS:
            raise InputError(f"{path}:1: expected header {','.join(COLUMNS)}, got "
                             f"{','.join(header) if header else 'nothing'}")
        data = {c: [] for c in COLUMNS}
        for line, row in enumerate(rows, start=2):
            if len(row) != len(COLUMNS):
                raise InputError(f"{path}:{line}: expected {len(COLUMNS)} fields, got {len(row)}")
            for c, v in zip(COLUMNS, row):
                try:
                    x = float(v)
                except ValueError:
                    raise InputError(f"{path}:{line}: field '{c}' is not a number: {v!r}")
                if x != x or x in (float("inf"), float("-inf")):
                    raise InputError(f"{path}:{line}: field '{c}' is not finite")
                data[c].append(x)
    if len(data["time"]) < 2:
        raise InputError(f"{path}: fewer than 2 rows")
    return data


def plot(joint, data, out_dir, title_prefix):
    """(joint name, curve, folder) => the PNG and SVG paths written"""
    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(8, 5.5),
                                      gridspec_kw={"height_ratios": [2, 1]})
    t = data["time"]
    top.plot(t, data["command"], label="command", color="tab:blue", linewidth=1.2,
             drawstyle="steps-post")
    top.plot(t, data["position"], label="position", color="tab:orange", linewidth=1.2)
    top.plot(t, data["error"], label="error", color="tab:green", linewidth=1.0)
    top.set_ylabel("rad")
    top.grid(True, alpha=0.3)
    top.legend(loc="best", fontsize=8)
    bottom.plot(t, data["control"], label="control", color="tab:red", linewidth=1.0)
    bottom.set_ylabel("effort, N·m")
    bottom.set_xlabel("time, s")
    bottom.grid(True, alpha=0.3)
    bottom.legend(loc="best", fontsize=8)
    fig.suptitle(f"{title_prefix}{joint}")
    fig.tight_layout()
    paths = []
    for ext in ("png", "svg"):
        path = os.path.join(out_dir, f"{joint}.{ext}")
        fig.savefig(path, dpi=110)
        paths.append(path)
    plt.close(fig)
    return paths


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("curves", help="folder written by armenv curves")
    parser.add_argument("--out", help="output folder (default: the curves folder)")
    parser.add_argument("--joints", help="comma-separated joints (default: every CSV)")
    parser.add_argument("--title-prefix", default="", help="text before the joint name")
    args = parser.parse_args(argv)
    out_dir = args.out or args.curves
    try:
        if not os.path.isdir(args.curves):
            raise InputError(f"{args.curves}: not a folder")
        names = sorted(f[:-4] for f in os.listdir(args.curves) if f.endswith(".csv"))
        if args.joints:
            wanted = args.joints.split(",")
            missing = [j for j in wanted if j not in names]
            if missing:
                raise InputError(f"{args.curves}: no CSV for joint(s) {', '.join(missing)}")
            names = wanted
        if not names:
            raise InputError(f"{args.curves}: no JOINT.csv files")
        os.makedirs(out_dir, exist_ok=True)
        for joint in names:
            data = read_curve(os.path.join(args.curves, joint + ".csv"))
            for p in plot(joint, data, out_dir, args.title_prefix):
                print(f"wrote {p}")
    except InputError as e:
        sys.stderr.write(f"plot_response.py: {e}\n")
        return 1
    except OSError as e:
        sys.stderr.write(f"plot_response.py: {e}\n")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
