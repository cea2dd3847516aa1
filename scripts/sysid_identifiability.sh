#!/bin/sh
# Issue 27 item 4: the identifiability of the paper arm's parameters under the shipped
# excitation (`armenv sysid excite` with its defaults: 60 s, 10 s periods, 5 harmonics, seed 0),
# and how much data each needs. The arm: the shipped paper_arm5.yaml with the Coulomb friction of
# docs/sysid.md's prior (20, 20, 10, 5, 1 N m; a real arm has some); recorded at 1 kHz, fitted
# with the sensor noise of docs/sysid.md (encoder 1.4e-5 rad, velocity 1e-3 rad/s, torque 0.1 %
# of each limit) on growing prefixes of the record (`sysid fit --seconds S`).
#
#   scripts/sysid_identifiability.sh [OUT_DIR]      (default: a fresh temporary folder)
#
# Writes OUT_DIR/identifiability.md (the table of docs/sysid.md) and prints it. Needs build/bin
# (or $ARMENV_BUILD_DIR/bin) and /usr/bin/python3.
set -eu
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
BIN="${ARMENV_BUILD_DIR:-$ROOT/build}/bin"
OUT="${1:-$(mktemp -d)}"
mkdir -p "$OUT"
MODELS="$ROOT/mjcf/models"
CONTROLLERS="$MODELS/paper_arm5_controllers.yaml"
PREFIXES="1 2 3 5 7 10 20 40 60"
NOISE="1.4e-5,1e-3,1e-3"
CUTOFF=5

/usr/bin/python3 - "$MODELS/paper_arm5.yaml" "$OUT/arm.yaml" <<'PY'
import sys
text = open(sys.argv[1]).read()
shipped = "dynamics: {damping: 1.0, friction: 0}"
for f in [20, 20, 10, 5, 1]:
    text = text.replace(shipped, "dynamics: {damping: 1.0, friction: %g}" % f, 1)
open(sys.argv[2], "w").write(text)
PY
"$BIN/armenv" model urdf "$OUT/arm.yaml" -o "$OUT/arm.urdf"
"$BIN/urdf2mjcf" "$OUT/arm.urdf" --controllers "$CONTROLLERS" --prune-collisions \
  --contact-pairs --quiet -o "$OUT/arm.xml"
printf 'timestep: 0.001\ncontrol_period: 0.001\ngravity_compensation: true\n' >"$OUT/khz.yaml"
"$BIN/armenv" sysid excite --model "$OUT/arm.xml" --config "$OUT/khz.yaml" \
  --spec "$OUT/arm.yaml" -o "$OUT/excite.h5" | grep -E '^(condition|design)' || true
for S in $PREFIXES; do
  "$BIN/armenv" sysid fit --data "$OUT/excite.h5" --spec "$OUT/arm.yaml" \
    -o "$OUT/fitted_$S.yaml" --seconds "$S" --noise "$NOISE" --cutoff "$CUTOFF" \
    --report "$OUT/report_$S.json" >/dev/null
done

/usr/bin/python3 - "$OUT" "$PREFIXES" "$NOISE" "$CUTOFF" <<'PY'
import json, sys
out, prefixes, noise, cutoff = sys.argv[1], [float(s) for s in sys.argv[2].split()], sys.argv[3], sys.argv[4]
reports = [json.load(open("%s/report_%g.json" % (out, s))) for s in prefixes]
base = [r["base_parameters"] for r in reports]
n = len(base[-1])
lines = ["Paper arm (Coulomb friction 20, 20, 10, 5, 1 N·m), the shipped excitation (`sysid excite` "
         "defaults: 60 s, 10 s periods, seed 0) at 1 kHz, sensor noise %s (qpos rad, qvel rad/s, "
         "effort fraction of each limit), %s Hz filter; fits of the first S s "
         "(`scripts/sysid_identifiability.sh`)." % (noise, cutoff), "",
         "| # | base parameter | value | rel. s.e. at 10 s | at 60 s | well identified from | "
         "needs (1/√T from the longest) |",
         "| --- | --- | --- | --- | --- | --- | --- |"]
counts = []
for k, s in enumerate(prefixes):
    counts.append(sum(1 for b in base[k] if b["well_identified"]))
never = 0
ratios = []
for j in range(n):
    rel = lambda k: abs(base[k][j]["standard_error"]) / max(abs(base[k][j]["estimate"]), 1e-300)
    well = [b[j]["well_identified"] for b in base]
    since = None
    for k in range(len(prefixes)):
        if all(well[k:]):
            since = prefixes[k]
            break
    if since is None:
        never += 1
        why = ("never: no measurable torque" if base[-1][j]["contribution"] < 1e-5
               else "never with this excitation")
    else:
        why = "%g s" % since
    k10 = prefixes.index(10)
    fmt = lambda v: ("%.2g %%" % (100 * v)) if v < 10 else "> 999 %"
    measurable = base[-1][j]["contribution"] >= 1e-5
    if measurable:
        ratios.append(rel(k10) / rel(-1))
    needs = prefixes[-1] * (rel(-1) / 0.05) ** 2
    needs = ("%.3g s" % needs) if measurable else "—"
    lines.append("| %d | `%s` | %.4g | %s | %s | %s | %s |" % (
        j + 1, base[-1][j]["combination"][:70], base[-1][j]["estimate"], fmt(rel(k10)),
        fmt(rel(-1)), why, needs))
std = reports[-1]["standard_parameters"]
status = {}
for p in std:
    status.setdefault(p["identifiable"], []).append(p["name"])
ratios.sort()
lines += ["", "Relative standard error at 10 s over that at %g s, median over the %d parameters "
          "with a measurable torque: %.2f (1/√T predicts %.2f)." % (
              prefixes[-1], len(ratios), ratios[len(ratios) // 2], (prefixes[-1] / 10) ** 0.5)]
lines += ["", "Well identified by prefix: " + ", ".join("%g s: %d" % (s, c) for s, c in
          zip(prefixes, counts)) + " (of %d base parameters)." % n,
          "Standard parameters: %d base (a base parameter of their own), %d only in combinations, "
          "%d that move no joint: %s." % (len(status.get("base", [])), len(status.get("combined", [])),
                                          len(status.get("none", [])),
                                          ", ".join(status.get("none", [])))]
text = "\n".join(lines) + "\n"
open(out + "/identifiability.md", "w").write(text)
print(text)
PY
echo "outputs in $OUT"
