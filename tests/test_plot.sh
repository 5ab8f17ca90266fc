#!/usr/bin/env bash
# The plotting script on synthetic run folders (2D and 3D, converging and flat bottoms): every
# figure is written and non-empty; a folder with only the summary still plots what it can.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
python=/usr/bin/python3
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
figures=(discharge wall_stress_static wall_stress_dynamic cross_sections displacement_vectors slice_load dt_histogram
         solid_fraction)
for case in "2" "3" "2 --flat" "3 --flat" "3 --mesh"; do
  set -- $case
  dir="$work/run_$1${2:-}"
  "$python" "$here/plot_fixture.py" "$dir" --dimension "$@" >/dev/null
  "$python" "$here/../scripts/plot_run.py" "$dir" >/dev/null
  for f in "${figures[@]}"; do
    [ -s "$dir/plots/$f.png" ] || { echo "missing $f.png for dimension $case"; exit 1; }
  done
done
sparse="$work/sparse"
mkdir -p "$sparse"
cp "$work/run_2/summary.json" "$work/run_2/timeseries.csv" "$sparse/"
"$python" "$here/../scripts/plot_run.py" "$sparse" >/dev/null
if "$python" "$here/../scripts/plot_run.py" "$work/does-not-exist" 2>/dev/null; then
  echo "a missing run folder must fail"; exit 1
fi
echo "plot script: all figures written"
