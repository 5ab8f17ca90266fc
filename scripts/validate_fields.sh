#!/usr/bin/env bash
# The coarse-grained fields, flow patterns and residence times of the paper's 3D hoppers, and a
# sweep over B that fits Beverloo from sweep.csv (issue 12's "done when"): the flat-bottomed
# hopper must show funnel flow with a dead zone, the 19° cone mass flow inside Jenike's
# boundary for its μ_w, the sweep Beverloo's exponent (R² of W^(1/p) against B ≥ 0.98).
# Usage: scripts/validate_fields.sh [OUT_DIR]   (default results/fields; about 6 minutes on 2 cores)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-results/fields}
binary=build/hopperdem
mkdir -p "$out"
for hopper in ff mf; do
  "$binary" run "examples/paper-3d-$hopper.toml" --out "$out/3d-$hopper" --quiet >"$out/3d-$hopper.log"
done
"$binary" sweep examples/paper/fig16-2d-sweep.toml --vary hopper.orifice=4:12:2 --vary hopper.half_angle=90,19 \
  --jobs 2 --no-plot --out "$out/sweep-2d" >"$out/sweep-2d.log"
/usr/bin/python3 - "$out" <<'PY'
import json, sys
out = sys.argv[1]
print("| hopper | verdict | Jenike (α_c for the measured δ) | dead zone: height, angle (R&T β) | stagnant share | mass-flow index | FIFO | residence from t_open, from insertion |")
print("|---|---|---|---|---|---|---|---|")
for name in ("3d-ff", "3d-mf"):
    s = json.load(open(f"{out}/{name}/summary.json"))
    f, r = s["flow_pattern"], s["residence"]
    j = f.get("jenike", {})
    angle = f"{f['boundary_angle']:.0f}°" if f.get("boundary_angle") else "–"
    index = ", ".join(f"{m['index']:.2f}" for m in f["mass_flow_index"])
    print(f"| {name} | {f['verdict']} | {j.get('verdict', '–')} (α = {j.get('half_angle', 0):g}° against "
          f"{j.get('critical_half_angle', float('nan')):.1f}°, δ = {f['internal_friction_angle']:.1f}°, "
          f"φ_w = {f['wall_friction_angle']:.1f}°) | {f['dead_zone_height']:.1f}σ, {angle} ({f['rose_tanaka_beta']:g}°) "
          f"| {100 * f['stagnant_fraction']:.1f} % | {index} "
          f"| {r['fifo_index']:+.2f} | {r['from_open']['mean']:.1f} ± {r['from_open']['sd']:.1f}, "
          f"{r['from_insertion']['mean']:.1f} ± {r['from_insertion']['sd']:.1f} |")
sweep = json.load(open(f"{out}/sweep-2d/sweep.json"))
print()
print("| 2D sweep over B | runs | fitted C | fitted k | R² of W^(1/1.5) against B |")
print("|---|---|---|---|---|")
for fit in sweep["beverloo_fits"]:
    print(f"| α = {fit['settings']['hopper.half_angle']}° | {fit['runs']} | {fit['coefficient']:.3f} | {fit['k']:.2f} | {fit['r2']:.4f} |")
PY
