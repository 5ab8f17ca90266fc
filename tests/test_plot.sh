#!/usr/bin/env bash
# The plotting script on synthetic run folders (2D and 3D, converging and flat bottoms, a mesh):
# every figure is written and non-empty; a folder with only the summary still plots what it
# can; the first-in-first-out index on orders whose rank correlation is known.
# `test_plot.sh figures "3 --flat"` plots one synthetic folder (one ctest entry each, so that
# they run side by side), `test_plot.sh others` the rest; no argument runs everything.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
python=/usr/bin/python3
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
figures=(discharge wall_stress_static wall_stress_dynamic cross_sections displacement_vectors slice_load dt_histogram
         solid_fraction residence_time layers fields_static fields_dynamic flow_pattern segregation repose drum)
cases=("2" "3" "2 --flat" "3 --flat" "3 --mesh" "2 --flat --arch cohesive" "3 --arch clog")
part="${1:-all}"
if [ "$part" = figures ]; then cases=("$2"); fi
folder() { echo "$work/run_$(echo "$1" | tr -d " -")"; }  # run_2, run_3flat, run_3archclog, ...
if [ "$part" != others ]; then
  for case in "${cases[@]}"; do
    dir="$(folder "$case")"
    set -- $case
    "$python" "$here/plot_fixture.py" "$dir" --dimension "$@" >/dev/null
    "$python" "$here/../scripts/plot_run.py" "$dir" >/dev/null
    for f in "${figures[@]}"; do
      [ -s "$dir/plots/$f.png" ] || { echo "missing $f.png for dimension $case"; exit 1; }
    done
  done
  if [ "$part" = figures ]; then echo "plot script: all figures written for dimension $case"; exit 0; fi
else  # the folders the checks below read, without their figures
  for case in "2" "2 --flat --arch cohesive" "3 --arch clog"; do
    dir="$(folder "$case")"
    set -- $case
    "$python" "$here/plot_fixture.py" "$dir" --dimension "$@" >/dev/null
  done
fi
sparse="$work/sparse"
mkdir -p "$sparse"
cp "$work/run_2/summary.json" "$work/run_2/timeseries.csv" "$sparse/"
"$python" "$here/../scripts/plot_run.py" "$sparse" >/dev/null
if "$python" "$here/../scripts/plot_run.py" "$work/does-not-exist" 2>/dev/null; then
  echo "a missing run folder must fail"; exit 1
fi
# The arch that stopped the flow (summary.json's "arch"): the flow pattern and the layers' last
# panel draw its span and crown, labelled by its kind; a run without one draws none.
"$python" - "$here/../scripts" "$work" <<'PY'
import json
import sys
from pathlib import Path
sys.path.insert(0, sys.argv[1])
import plot_run  # noqa: F401  (the Agg backend)
from plot_run.fields import plot_flow_pattern
from plot_run.particles import plot_layers
from plot_run.reader import Run
work = Path(sys.argv[2])
def labels(fig):
    return [line.get_label() for ax in fig.axes for line in ax.get_lines()]
for folder, kind in (("run_2flatarchcohesive", "cohesive arch"), ("run_3archclog", "arch (clog)"), ("run_2", None)):
    run = Run(work / folder, json.loads((work / folder / "summary.json").read_text()))
    for plot in (plot_flow_pattern, plot_layers):
        found = [label for label in labels(plot(run)) if "arch" in label]
        if kind is None:
            assert not found, f"{folder} {plot.__name__}: an arch drawn where there is none: {found}"
        else:
            assert any(label.startswith(kind) and "span 6.20σ" in label and "crown 2.40σ" in label for label in found), \
                f"{folder} {plot.__name__}: no '{kind}' line: {labels(plot(run))}"
# The wall the verdict counts stagnant is drawn in funnel flow, and a mass-flow map with
# nothing labelled has no legend (an empty box before).
funnel = plot_flow_pattern(Run(work / "run_2flatarchcohesive", json.loads((work / "run_2flatarchcohesive" / "summary.json").read_text())))
assert any(label.startswith("stagnant wall (15 %)") for label in labels(funnel)), labels(funnel)
mass = plot_flow_pattern(Run(work / "run_2", json.loads((work / "run_2" / "summary.json").read_text())))
assert mass.axes[0].get_legend() is None, "an empty legend on a mass-flow map"
PY
# A sweep over the orifice and a cohesion setting (issue 28), as `hopperdem sweep` writes it: B_c
# bracketed at each Bo by the largest orifice that arched and the smallest that flowed, the line
# through the midpoints (B_c = 3 + 10 Bo here), and sweep_critical_outlet.png drawn.
sweep="$work/sweep"
mkdir -p "$sweep"
"$python" - "$sweep" <<'PY'
import sys
header = ("run,status,hopper.orifice,contact.surface_energy,dimension,rate,beverloo_rate,flow_pattern,"
          "arched,arch_span,arch_height,bond_number")
rows = [header]
for energy, bond in ((0.1, 0.2), (0.2, 0.4), (0.4, 0.8)):
    critical = 3 + 10 * bond  # arches below it, flows above
    for b in (3, 4, 6, 8, 10, 12):
        arched = b < critical
        rows.append(f"orifice-{b}_surface_energy-{energy},finished,{b},{energy},2,{'' if arched else 0.5 * b},,,"
                    f"{'true' if arched else 'false'},{b + 1 if arched else ''},{0.5 * b if arched else ''},{bond}")
rows.append("orifice-14_surface_energy-0.4,unfinished,14,0.4,,,,,,,,")
open(sys.argv[1] + "/sweep.csv", "w").write("\n".join(rows) + "\n")
PY
"$python" "$here/../scripts/plot_sweep.py" "$sweep" >/dev/null
for f in sweep_orifice sweep_surface_energy sweep_critical_outlet; do
  [ -s "$sweep/$f.png" ] || { echo "missing $f.png of the cohesion sweep"; exit 1; }
done
"$python" - "$here/../scripts" "$sweep" <<'PY'
import csv, sys
sys.path.insert(0, sys.argv[1])
import plot_sweep
rows = [r for r in csv.DictReader(open(sys.argv[2] + "/sweep.csv")) if r["status"] == "finished"]
assert plot_sweep.cohesion_key([k for k in rows[0] if "." in k]) == "contact.surface_energy"
points = plot_sweep.critical_outlets(rows, "contact.surface_energy")
assert points == {("2", 0.2): (4.0, 6.0), ("2", 0.4): (6.0, 8.0), ("2", 0.8): (10.0, 12.0)}, points
slope, intercept = plot_sweep.jenike_trend([(x, p) for (_, x), p in points.items()])
assert abs(slope - 10.0) < 1e-9 and abs(intercept - 3.0) < 1e-9, (slope, intercept)  # midpoints 5, 7, 11
without = [dict(r, bond_number="") for r in rows]  # no cohesion block yet: against the varied key
assert sorted(x for _, x in plot_sweep.critical_outlets(without, "contact.surface_energy")) == [0.1, 0.2, 0.4]
PY
# A sweep of rotating drums over the angular velocity: the angle against it and against the
# Froude number.
drums="$work/drums"
mkdir -p "$drums"
"$python" - "$drums" <<'PY'
import sys
rows = ["run,status,mesh.motions.drum.angular_velocity,dimension,rate,froude,drum_angle,drum_angle_sd,drum_samples,"
        "drum_fill_fraction"]
for omega, angle in ((0.01, 28.0), (0.0316, 30.0), (0.1, 34.0), (0.173, 38.0)):
    rows.append(f"angular_velocity-{omega},finished,{omega},3,,{omega * omega * 10},{angle},1.5,25,0.5")
open(sys.argv[1] + "/sweep.csv", "w").write("\n".join(rows) + "\n")
PY
"$python" "$here/../scripts/plot_sweep.py" "$drums" >/dev/null
for f in sweep_angular_velocity sweep_froude; do
  [ -s "$drums/$f.png" ] || { echo "missing $f.png of the drum sweep"; exit 1; }
done
# The first-in-first-out index is Spearman's rank correlation: +1, -1, and 1 - 6 sum(d^2)/(n(n^2-1)).
"$python" - "$here/../scripts" <<'PY'
import math, sys
sys.path.insert(0, sys.argv[1])
import plot_run
assert plot_run.fifo_index([1, 2, 3, 4], [10, 20, 30, 40]) == 1.0
assert plot_run.fifo_index([1, 2, 3, 4], [40, 30, 20, 10]) == -1.0
assert abs(plot_run.fifo_index([1, 2, 3, 4], [2, 1, 4, 3]) - 0.6) < 1e-12  # every rank off by one
assert math.isnan(plot_run.fifo_index([1], [5]))
PY
echo "plot script: the sparse folder, the arches, the sweeps and the FIFO index"
