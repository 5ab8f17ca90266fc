#!/usr/bin/env bash
# The flow-pattern verdict on cones of 15, 30, 45 and 60 degrees' half-angle with a rough wall
# (examples/flow-pattern/cone.toml, mu_w = 0.5), beside Jenike's mass-flow boundary for each
# run's measured delta (issue 41's "done when"): the verdict, the stagnant share of the wall and
# of the bed, where on the wall the bed rests, and Jenike's verdict; and the 15° cone with a
# smooth wall (mu_w = 0.1), inside Jenike's boundary, for mass flow. It fails where a verdict
# differs from Jenike's.
# Usage: scripts/validate_flow_pattern.sh [OUT_DIR]   (default results/flow-pattern; about 3 minutes on 2 cores)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-results/flow-pattern}
mkdir -p "$out"
build/hopperdem sweep examples/flow-pattern/cone.toml --vary hopper.half_angle=15,30,45,60 --jobs 2 \
  --out "$out/sweep" >"$out/sweep.log"
build/hopperdem run examples/flow-pattern/cone.toml --set hopper.half_angle=15 --set contact.wall_friction=0.1 \
  --quiet --out "$out/smooth-15" >"$out/smooth-15.log"
/usr/bin/python3 - "$out/sweep" <<'PY'
import csv, json, math, sys
from pathlib import Path
sweep = Path(sys.argv[1])
print("| half-angle α | verdict | stagnant wall | where (z, σ) | stagnant bed | mass-flow index | Jenike: α_c (δ measured) | Jenike's verdict | warnings |")
print("|---|---|---|---|---|---|---|---|---|")
runs = [sweep / "runs" / row["run"] for row in csv.DictReader(open(sweep / "sweep.csv"))] + [sweep.parent / "smooth-15"]
disagree = []
for run in runs:
    s = json.load(open(run / "summary.json"))
    f = s["flow_pattern"]
    j = f.get("jenike", {})
    where = ", ".join(f"{w['from'][1]:.1f}–{w['to'][1]:.1f}" for w in f["stagnant_wall"]) or "–"
    index = ", ".join(f"{m['index']:.2f}" for m in f["mass_flow_index"])
    if f["verdict"] != j.get("verdict"):
        disagree.append(run.name)
    print(f"| {s['hopper']['half_angle']:g}°, μ_w = {s['flow_pattern']['wall_friction_angle'] and math.tan(math.radians(f['wall_friction_angle'])):.1f} | {f['verdict']} | {100 * f['stagnant_wall_fraction']:.0f} % | {where} "
          f"| {100 * f['stagnant_fraction']:.1f} % | {index} | {j.get('critical_half_angle', float('nan')):.1f}° "
          f"(δ = {f['internal_friction_angle']:.1f}°, φ_w = {f['wall_friction_angle']:.1f}°) | {j.get('verdict', '–')} "
          f"| {len(s.get('warnings', []))} |")
if disagree:
    sys.exit(f"the verdict differs from Jenike's for {', '.join(disagree)}")
PY
