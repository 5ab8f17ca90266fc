#!/usr/bin/env bash
# The paper's 2D and 3D funnel-flow discharge on 2 and 4 MPI ranks against one process: the
# discharge rate W within 3 %. Each bed is filled and settled once, as one process (its static
# snapshot at t_open); the discharge from that bed then runs as one process and over 2 and 4
# ranks, so that the runs differ only by the rounding at the rank boundaries, which grows
# chaotically during the discharge. The 3D hopper's W then agrees to 0.1 %; the 2D hopper's
# 2 000 discs scatter by about 2 % from run to run, so its W is the mean over four beds (seeds).
# (Whole runs, fill included, differ by the chaos of the fill too: scripts/validate_mpi.sh.)
# Usage: test_mpi_discharge.sh HOPPERDEM MPIEXEC EXAMPLES_DIR
set -euo pipefail
binary=$1 mpiexec=$2 examples=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
python=/usr/bin/python3
quiet=(--quiet --no-plot --set simulation.threads=1 --set output.snapshot_interval=0)
status=0
# scenario, the discharge's time step (from a file, the time-step check allows for a fall from
# the hopper's top: below the examples' 0.001), seeds
# The one-process runs (one thread each) two at a time, one a core; the ranks' runs alone.
pids=()
in_pairs() {  # runs "$@" in the background, waiting first while two are running
  while [ "$(jobs -rp | wc -l)" -ge 2 ]; do wait -n || true; done
  "$@" &
  pids+=($!)
}
wait_all() {  # each run started by in_pairs, any failure failing the test
  local pid
  for pid in "${pids[@]}"; do wait "$pid" || { echo "a one-process run failed"; exit 1; }; done
  pids=()
}
for case in "paper-2d-ff 0.0005 1 2 3 4" "paper-3d-ff 0.00075 1"; do
  read -r scenario step seeds <<<"$case"
  toml="$examples/$scenario.toml"
  open=$(sed -n 's/^open *= *\([0-9.]*\).*/\1/p' "$toml")
  stop=$(sed -n 's/^stop *= *\([0-9.]*\).*/\1/p' "$toml")
  for seed in $seeds; do
    in_pairs "$binary" run "$toml" --out "$work/$scenario-$seed-fill" "${quiet[@]}" --set simulation.seed="$seed" \
      --set time.stop="$($python -c "print($open + 0.01)")" >/dev/null
  done
  wait_all
  discharge_of() {  # the discharge's settings for one seed's bed
    local fill="$work/$scenario-$1-fill"
    local static
    static=$(awk -F, '$4 == "static" {print $5}' "$fill/snapshots.csv")
    discharge=("${quiet[@]}" --set output.snapshot_csv=false --set fill.method=file --set particles.file="$fill/$static"
               --set time.open=0 --set time.stop="$($python -c "print($stop - $open)")" --set time.step="$step")
  }
  for seed in $seeds; do
    discharge_of "$seed"
    in_pairs "$binary" run "$toml" --out "$work/$scenario-$seed-1" "${discharge[@]}" >/dev/null
  done
  wait_all
  for seed in $seeds; do
    discharge_of "$seed"
    for ranks in 2 4; do
      OMP_NUM_THREADS=1 "$mpiexec" -np "$ranks" --oversubscribe --allow-run-as-root "$binary" run "$toml" \
        --out "$work/$scenario-$seed-$ranks" "${discharge[@]}" >/dev/null
    done
  done
  $python - "$work" "$scenario" $seeds <<'PY' || status=1
import json, sys
work, scenario, seeds = sys.argv[1], sys.argv[2], sys.argv[3:]
def w(seed, ranks):
    return json.load(open(f"{work}/{scenario}-{seed}-{ranks}/summary.json"))["discharge"]["mean_rate"]
mean = {ranks: sum(w(s, ranks) for s in seeds) / len(seeds) for ranks in (1, 2, 4)}
failed = False
for ranks in (1, 2, 4):
    each = ", ".join(f"{w(s, ranks):.3f}" for s in seeds)
    off = mean[ranks] / mean[1] - 1
    verdict = "ok" if abs(off) <= 0.03 else "FAIL (allowed: within 3 %)"
    failed |= abs(off) > 0.03
    print(f"{scenario} on {ranks} rank(s): W = {mean[ranks]:.3f} ({each}), {off:+.2%} against one process: {verdict}")
sys.exit(1 if failed else 0)
PY
done
exit $status
