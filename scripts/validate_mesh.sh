#!/usr/bin/env bash
# The paper's 3D mass-flow hopper (D = 14, B = 9, 19° cone) as its analytic walls and as
# triangle meshes (`hopperdem shape`, 128 corners per circle, cells of about 2σ), each given the
# same settled bed, left 2 time units to settle in its walls (the static wall-stress window),
# then discharged: the discharge rate W of the mesh against the analytic walls (issue: within
# 3 %) and the wall-stress profiles (the mesh's triangles gathered into the analytic walls'
# height bands; issue: within 5 %).
# Usage: scripts/validate_mesh.sh [OUT_DIR]   (default results/mesh-validation; CSVs + table)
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
           --set time.open=2 --set time.stop=27 --set time.step=0.00075)
mkdir -p "$out/mesh"
"$binary" shape "$scenario" --set mesh.segments=128 --out "$out/mesh" >"$out/mesh/surfaces.toml"
{ cat "$scenario"; grep -v '^\[container\]\|^kind\|^#' "$out/mesh/surfaces.toml"; } >"$out/mesh/scenario.toml"
"$binary" run "$scenario" --out "$out/analytic" "${discharge[@]}" >/dev/null
"$binary" run "$out/mesh/scenario.toml" --out "$out/meshed" "${discharge[@]}" --set container.kind=mesh >/dev/null
/usr/bin/python3 - "$out" <<'PY' | tee "$out/validation.csv"
import csv, json, sys
out = sys.argv[1]
w = {k: json.load(open(f"{out}/{k}/summary.json"))["discharge"]["mean_rate"] for k in ("analytic", "meshed")}

def rows(run):
    with open(f"{out}/{run}/wall_stress.csv") as f:
        return [r for r in csv.DictReader(f) if r["patch"] != "gate"]

# The analytic walls' bands (cylinder and cone), and the mesh's triangles by their mid-height.
analytic, meshed = rows("analytic"), rows("meshed")
profile = open(f"{out}/profiles.csv", "w")
profile.write("window,height_low,height_high,analytic_normal,mesh_normal,analytic_shear,mesh_shear\n")
print("quantity,analytic,mesh,mesh_over_analytic")
print(f"W,{w['analytic']:.4f},{w['meshed']:.4f},{w['meshed'] / w['analytic']:.4f}")
for window in ("static", "dynamic"):
    bands = [r for r in analytic if r["window"] == window and float(r["height_high"]) > float(r["height_low"])]
    tris = [r for r in meshed if r["window"] == window]
    load = {"analytic": 0.0, "mesh": 0.0}
    deviation = 0.0
    for band in bands:
        low, high = float(band["height_low"]), float(band["height_high"])
        inside = [t for t in tris if low <= float(t["height"]) < high]
        area = sum(float(t["area"]) for t in inside)
        if area == 0:
            continue
        normal = sum(float(t["normal_stress"]) * float(t["area"]) for t in inside) / area
        shear = sum(float(t["tangential_stress"]) * float(t["area"]) for t in inside) / area
        a_normal, band_area = float(band["normal_stress"]), float(band["area"])
        load["analytic"] += a_normal * band_area
        load["mesh"] += normal * band_area
        deviation += abs(normal - a_normal) * band_area
        profile.write(f"{window},{low:.4g},{high:.4g},{a_normal:.6g},{normal:.6g},{band['tangential_stress']},{shear:.6g}\n")
    print(f"{window}_wall_normal_load,{load['analytic']:.2f},{load['mesh']:.2f},{load['mesh'] / load['analytic']:.4f}")
    print(f"{window}_profile_mean_abs_deviation,,,{deviation / load['analytic']:.4f}")
PY
