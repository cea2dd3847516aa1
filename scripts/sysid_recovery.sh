#!/bin/sh
# The recovery experiment of docs/sysid.md with the command-line tools only: a paper arm whose
# link densities, joint damping, Coulomb friction and armature are moved by up to +-50 % (the
# truth; armature goes through URDF as armenv's <dynamics armature=...>) is
# excited with a trajectory designed on the unperturbed arm (the prior), recorded at 1 kHz,
# fitted back with `armenv sysid fit`, and the fitted spec replays a held-out recording.
#
#   scripts/sysid_recovery.sh [OUT_DIR]      (default: a fresh temporary folder)
#
# Prints each well-identified base parameter's error against the truth's, the held-out figures,
# "recovery: N well identified of 42, worst E %" and the round trip of the fitted spec through
# `armenv model urdf`, `urdf2mjcf` and `armenv rollout`, and draws the held-out figure
# (scripts/plot_sysid.py; SYSID_FIGURE=scripts/figures/sysid_heldout_paper_arm.png regenerates
# the one docs/sysid.md shows, else OUT_DIR/sysid_heldout.png). Needs build/bin (or
# $ARMENV_BUILD_DIR/bin) and /usr/bin/python3 (python3-h5py for the round trip).
set -eu
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
BIN="${ARMENV_BUILD_DIR:-$ROOT/build}/bin"
OUT="${1:-$(mktemp -d)}"
mkdir -p "$OUT"
MODELS="$ROOT/mjcf/models"
CONTROLLERS="$MODELS/paper_arm5_controllers.yaml"

# the prior: the paper arm with Coulomb friction (its spec has none); the truth: perturbed
/usr/bin/python3 - "$MODELS/paper_arm5.yaml" "$OUT" <<'EOF'
import sys
text = open(sys.argv[1]).read()
friction = [20, 20, 10, 5, 1]
armature = [2, 2, 1, 0.5, 0.1]
density = [1.0, 1.4, 0.6, 1.3, 0.7, 1.5]
damping = [1.5, 0.6, 1.3, 0.5, 1.2]
scale = [0.7, 1.4, 0.5, 1.3, 0.8]
armature_scale = [1.3, 0.5, 1.5, 0.7, 1.4]
shipped = "dynamics: {damping: 1.0, friction: 0}"
prior, truth = text, text
for k in range(5):
    prior = prior.replace(shipped, "dynamics: {damping: 1.0, friction: %g, armature: %g}"
                          % (friction[k], armature[k]), 1)
    truth = truth.replace(shipped, "dynamics: {damping: %g, friction: %g, armature: %g}"
                          % (damping[k], friction[k] * scale[k], armature[k] * armature_scale[k]),
                          1)
for l in range(6):
    truth = truth.replace("density: 1024\n", "density: %g\n" % (1024 * density[l]), 1)
open(sys.argv[2] + "/prior.yaml", "w").write(prior)
open(sys.argv[2] + "/truth.yaml", "w").write(truth)
EOF
"$BIN/armenv" model urdf "$OUT/truth.yaml" -o "$OUT/truth.urdf"
"$BIN/urdf2mjcf" "$OUT/truth.urdf" --controllers "$CONTROLLERS" --prune-collisions \
  --contact-pairs --quiet -o "$OUT/truth.xml"
printf 'timestep: 0.001\ncontrol_period: 0.001\ngravity_compensation: true\n' >"$OUT/khz.yaml"

# excitation designed on the prior, played on the truth: 60 s to fit, 20 s held out
"$BIN/armenv" sysid excite --model "$OUT/truth.xml" --config "$OUT/khz.yaml" \
  --spec "$OUT/prior.yaml" --duration 60 --seed 1 -o "$OUT/data.h5"
"$BIN/armenv" sysid excite --model "$OUT/truth.xml" --config "$OUT/khz.yaml" \
  --spec "$OUT/prior.yaml" --duration 20 --seed 2 -o "$OUT/heldout.h5" >/dev/null

# the fit, and the truth's own base parameters (the "prior" column of a fit from the truth)
"$BIN/armenv" sysid fit --data "$OUT/data.h5" --spec "$OUT/prior.yaml" -o "$OUT/fitted.yaml" \
  --heldout "$OUT/heldout.h5" --controllers "$CONTROLLERS" --report "$OUT/report.json" \
  --heldout-csv "$OUT/heldout.csv" | grep -E '^(data|fit|torque|held-out)'
"$BIN/armenv" sysid fit --data "$OUT/data.h5" --spec "$OUT/truth.yaml" -o "$OUT/truth_fit.yaml" \
  --report "$OUT/truth_report.json" >/dev/null
/usr/bin/python3 - "$OUT/report.json" "$OUT/truth_report.json" <<'EOF'
import json, sys
fit = json.load(open(sys.argv[1]))["base_parameters"]
truth = json.load(open(sys.argv[2]))["base_parameters"]
worst, well = 0.0, 0
for f, t in zip(fit, truth):
    assert f["combination"] == t["combination"]
    if not f["well_identified"]:
        continue
    well += 1
    err = abs(f["estimate"] - t["prior"]) / abs(t["prior"])
    worst = max(worst, err)
    print("  %-60.60s truth %11.5g fit %11.5g  %7.3f %%" % (f["combination"], t["prior"],
                                                           f["estimate"], 100 * err))
print("recovery: %d well identified of %d, worst %.3g %%" % (well, len(fit), 100 * worst))
EOF

# the round trip: the fitted spec through `armenv model urdf`, `urdf2mjcf` and `armenv rollout`
# replays the held-out actions (the fitted armature included: <dynamics armature=...>)
"$BIN/armenv" model urdf "$OUT/fitted.yaml" -o "$OUT/fitted.urdf"
"$BIN/urdf2mjcf" "$OUT/fitted.urdf" --controllers "$CONTROLLERS" --prune-collisions \
  --contact-pairs --quiet -o "$OUT/fitted.xml"
"$BIN/armenv" rollout --model "$OUT/fitted.xml" --config "$OUT/khz.yaml" \
  --policy "actions:$OUT/heldout.h5" --max-episode-steps 20000 --task none --quiet \
  --out "$OUT/replay.h5" >/dev/null
/usr/bin/python3 - "$OUT/heldout.h5" "$OUT/replay.h5" <<'EOF'
import sys
try:
    import h5py
    import numpy as np
except ImportError:
    print("round trip: skipped (needs python3-h5py and python3-numpy)")
    sys.exit(0)
a = h5py.File(sys.argv[1])["episode_000000/observations"][:, :5]
b = h5py.File(sys.argv[2])["episode_000000/observations"][:, :5]
print("round trip (model urdf, urdf2mjcf, rollout): held-out qpos RMS per joint, rad:",
      " ".join("%.3g" % v for v in np.sqrt(((a - b) ** 2).mean(0))))
EOF
# the figure of docs/sysid.md: the held-out run against the prior's and the fitted spec's replays
if /usr/bin/python3 -c "import matplotlib, numpy" 2>/dev/null; then
  /usr/bin/python3 "$ROOT/scripts/plot_sysid.py" "$OUT/heldout.csv" \
    -o "${SYSID_FIGURE:-$OUT/sysid_heldout.png}" \
    --title "paper arm, perturbed up to 50 %: 20 s held out, prior vs fitted spec"
else
  echo "figure: skipped (needs python3-matplotlib and python3-numpy)"
fi
echo "outputs in $OUT"
