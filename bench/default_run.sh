#!/usr/bin/env bash
# The default run (examples/paper-3d-ff.toml: the paper's 3D FF hopper, CI + Mindlin) timed with
# two binaries in one invocation, on 1 and 2 threads, interleaved:
#   bash bench/default_run.sh OLD_BINARY NEW_BINARY [OUT.csv]
# Prints and writes binary,threads,wall_seconds,particle_steps_per_second,discharge_rate.
set -euo pipefail
cd "$(dirname "$0")/.."
old=$1 new=$2 out=${3:-/dev/stdout}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
echo "binary,threads,wall_seconds,particle_steps_per_second,discharge_rate" >"$work/table.csv"
for threads in 1 2; do
  for which in old new; do
    binary=${!which}
    start=$(date +%s.%N)
    "$binary" run examples/paper-3d-ff.toml --out "$work/$which-$threads" --quiet --no-plot \
      --set simulation.threads="$threads" >/dev/null
    end=$(date +%s.%N)
    /usr/bin/python3 - "$work/$which-$threads/summary.json" "$which" "$threads" "$start" "$end" >>"$work/table.csv" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
print(f"{sys.argv[2]},{sys.argv[3]},{float(sys.argv[5]) - float(sys.argv[4]):.1f},"
      f"{s['performance']['particle_steps_per_second']:.4g},{s['discharge']['mean_rate']:.2f}")
PY
  done
done
cat "$work/table.csv" >"$out"
[ "$out" = /dev/stdout ] || cat "$work/table.csv"
