#!/usr/bin/env bash
# The paper's 2D and 3D funnel-flow hoppers as one process and over 2 and 4 MPI ranks: the
# discharge rate W of each against the one-process run (issue: within 3 %). One thread per
# process, so that the ranks do not fight over the cores for the threads too.
# Usage: scripts/validate_mpi.sh [OUT_DIR]   (default results/mpi-validation; CSV + table)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-results/mpi-validation}
mkdir -p "$out"
binary=build/hopperdem
mpi=(mpirun --oversubscribe --allow-run-as-root)
echo "scenario,ranks,W,W_over_one_process,wall_seconds" >"$out/validation.csv"
for scenario in paper-2d-ff paper-3d-ff; do
  one=""
  for ranks in 1 2 4; do
    dir="$out/$scenario-$ranks"
    if [ "$ranks" -eq 1 ]; then
      "$binary" run "examples/$scenario.toml" --out "$dir" --quiet --no-plot --set simulation.threads=1 >/dev/null
    else
      OMP_NUM_THREADS=1 "${mpi[@]}" -np "$ranks" "$binary" run "examples/$scenario.toml" --out "$dir" --quiet \
        --no-plot --set simulation.threads=1 >/dev/null
    fi
    read -r w wall < <(/usr/bin/python3 -c "import json,sys; s=json.load(open(sys.argv[1])); \
print(s['discharge']['mean_rate'], s['performance']['wall_seconds'])" "$dir/summary.json")
    [ -n "$one" ] || one=$w
    ratio=$(/usr/bin/python3 -c "print(f'{$w / $one:.4f}')")
    echo "$scenario,$ranks,$w,$ratio,$wall" | tee -a "$out/validation.csv"
  done
done
