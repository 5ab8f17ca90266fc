#!/usr/bin/env bash
# Strong scaling at 10^6 spheres over MPI ranks and OpenMP threads, and what travels between
# the ranks (docs/scaling.md). The paper's 3D hopper scaled by 5 in width and 6 in height
# (D = 70, H = 300, B = 9), packed as a lattice of spacing 1 sigma with the Hooke law (cut-off
# 1 sigma: neighbours touch; the CI law's 1.2 sigma cut-off would leave them apart), the orifice
# open from the start; 300 steps. Each configuration once, one after the other.
# Usage: bench/mpi_scaling.sh [OUT_CSV]   (default bench/results/mpi-scaling.csv)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-bench/results/mpi-scaling.csv}
binary=build/hopperdem
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
settings=(--quiet --no-plot --set contact.law=hooke --set particles.count=1000000 --set fill.method=lattice --set fill.lattice_spacing=1.0
          --set fill.lattice_bottom=1 --set hopper.diameter=70 --set hopper.height=300 --set time.open=0
          --set time.stop=0.3 --set output.snapshot_interval=0 --set output.snapshot_csv=false
          --set measure.static_window=[1,2] --set measure.dynamic_window=[1,2])
# stepping: the stages of the steps (rank 0's, waits for the other ranks included), without the
# set-up and the two snapshots of 10^6 particles that every configuration writes alike
echo "ranks,threads_per_rank,particles,stepping_particle_steps_per_second,stepping_seconds,wall_seconds,imbalance,busy_imbalance,ghost_fraction,bytes_sent_per_step,timed" >"$out"
run() {  # ranks threads timed(yes/no: oversubscribed runs measure only what travels)
  local ranks=$1 threads=$2 timed=$3 dir="$work/$1x$2"
  if [ "$ranks" -eq 1 ]; then
    "$binary" run examples/paper-3d-ff.toml --out "$dir" "${settings[@]}" --set simulation.threads="$threads" >/dev/null
  else
    OMP_NUM_THREADS=$threads mpirun -np "$ranks" --oversubscribe --allow-run-as-root "$binary" run \
      examples/paper-3d-ff.toml --out "$dir" "${settings[@]}" --set simulation.threads="$threads" >/dev/null
  fi
  /usr/bin/python3 - "$dir/summary.json" "$ranks" "$threads" "$timed" <<'PY' | tee -a "$out"
import json, sys
s = json.load(open(sys.argv[1])); p, q = s["performance"], s["parallel"]
stepping = sum(p["stage_seconds"].values())
busy = p["busy_seconds_per_rank"]
print(f"{sys.argv[2]},{sys.argv[3]},{s['particles']['inserted']},{p['particle_steps'] / stepping:.4g},{stepping:.2f},"
      f"{p['wall_seconds']:.2f},{q['imbalance']:.3f},{max(busy) * len(busy) / sum(busy):.3f},{q['ghost_fraction']:.4f},"
      f"{q['bytes_sent_per_step']:.4g},{sys.argv[4]}")
PY
}
# this 2-core machine: one process on 1 and 2 threads against 2 ranks of 1 thread
run 1 1 yes
run 1 2 yes
run 2 1 yes
run 1 1 yes  # again: the machine drifts by several per cent within minutes
# oversubscribed: only the ghost fraction and the bytes per step mean anything
run 4 1 no
run 8 1 no
