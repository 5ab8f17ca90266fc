#!/usr/bin/env bash
# The paper's 3D mass-flow hopper (D = 14, B = 9, 19° cone) as its analytic walls and as
# triangle meshes (`hopperdem shape`, 128 corners per circle), discharged from the same settled
# bed: the discharge rate W of the mesh against the analytic walls (issue: within 3 %).
# Usage: scripts/validate_mesh.sh [OUT_DIR]   (default results/mesh-validation; CSV + table)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-results/mesh-validation}
binary=build/hopperdem
scenario=examples/paper-3d-mf.toml
mkdir -p "$out"
out=$(realpath "$out")
quiet=(--quiet --no-plot --set simulation.threads=1 --set output.snapshot_interval=0)
"$binary" run "$scenario" --out "$out/fill" "${quiet[@]}" --set time.stop=50.01 >/dev/null
static=$(awk -F, '$4 == "static" {print $5}' "$out/fill/snapshots.csv")
# From a file, the time-step check allows for a fall from the hopper's top: a smaller step.
discharge=("${quiet[@]}" --set output.snapshot_csv=false --set fill.method=file --set particles.file="$out/fill/$static"
           --set time.open=0 --set time.stop=25 --set time.step=0.00075)
mkdir -p "$out/mesh"
"$binary" shape "$scenario" --set mesh.segments=128 --out "$out/mesh" >"$out/mesh/surfaces.toml"
{ cat "$scenario"; grep -v '^\[container\]\|^kind\|^#' "$out/mesh/surfaces.toml"; } >"$out/mesh/scenario.toml"
"$binary" run "$scenario" --out "$out/analytic" "${discharge[@]}" >/dev/null
"$binary" run "$out/mesh/scenario.toml" --out "$out/meshed" "${discharge[@]}" --set container.kind=mesh >/dev/null
/usr/bin/python3 - "$out" <<'PY' | tee "$out/validation.csv"
import json, sys
out = sys.argv[1]
w = {k: json.load(open(f"{out}/{k}/summary.json"))["discharge"]["mean_rate"] for k in ("analytic", "meshed")}
print("walls,W,W_over_analytic")
for k in ("analytic", "meshed"):
    print(f"{k},{w[k]:.4f},{w[k] / w['analytic']:.4f}")
PY
