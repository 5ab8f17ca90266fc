#!/usr/bin/env bash
# Mixed precision against double by statistics (issue 30): the paper's 2D FF, 3D FF and 3D MF
# hoppers and a 2D bidisperse mixture, five seeds in each precision (simulation.precision =
# "double" and "mixed"), one thread each, two runs at a time. For each measurement the mixed
# mean is compared with the double mean in units of the standard error of their difference,
# z = (mean_mixed - mean_double) / sqrt(se_double^2 + se_mixed^2): a mixed run is
# indistinguishable from double where |z| <= 2 (the seeds' own scatter decides, not rounding).
# Prints the table docs/validation.md holds.
# Usage: [HOPPERDEM=BINARY] [CASES="paper-2d-ff paper-3d-mf"] scripts/validate_precision.sh [OUT_DIR] [SEEDS]
#        (default results/precision, 5 seeds, all four cases; about 30 minutes on 2 cores; runs
#        already in OUT_DIR are kept, so a second call with more seeds adds only the new ones)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-results/precision}
seeds=${2:-5}
binary=${HOPPERDEM:-build/hopperdem}  # HOPPERDEM: another build
[ -x "$binary" ] || bash scripts/setup.sh
mkdir -p "$out"
all="paper-2d-ff:examples/paper-2d-ff.toml paper-3d-ff:examples/paper-3d-ff.toml
paper-3d-mf:examples/paper-3d-mf.toml mixture-2d-ff:examples/mixtures/bidisperse-2d-ff.toml"
chosen=${CASES:-paper-2d-ff paper-3d-ff paper-3d-mf mixture-2d-ff}
cases=$(for entry in $all; do if [[ " $chosen " == *" ${entry%%:*} "* ]]; then echo "$entry"; fi; done)
jobs=()
for entry in $cases; do
  for precision in double mixed; do
    for seed in $(seq 1 "$seeds"); do
      name="${entry%%:*}-$precision-$seed"
      [ -f "$out/$name/summary.json" ] || jobs+=("$name ${entry#*:} $precision $seed")
    done
  done
done
echo "${#jobs[@]} runs to do in $out" >&2
printf '%s\n' "${jobs[@]}" | xargs -r -P 2 -L 1 bash -c '
  "$0" run "$2" --out "'"$out"'/$1" --quiet --no-plot --set simulation.threads=1 \
    --set simulation.precision="$3" --set simulation.seed="$4" > "'"$out"'/$1.log" 2>&1 \
    || { echo "run $1 failed: see '"$out"'/$1.log" >&2; exit 255; }' "$binary"
/usr/bin/python3 - "$out" "$seeds" $chosen <<'PY'
import json, math, statistics, sys
out, seeds, cases = sys.argv[1], int(sys.argv[2]), sys.argv[3:]

def get(summary, path):
    for key in path.split("."):
        summary = summary[key]
    return summary

quantities = [  # (label, summary path, cases it applies to)
    ("W (discharge rate)", "discharge.mean_rate", None),
    ("bulk density", "measurement.bulk_density", None),
    ("static wall stress (mean normal)", "wall_stress.static.mean_normal_stress", None),
    ("static wall stress / hydrostatic", "wall_stress.static.hydrostatic_ratio", None),
    ("dynamic wall stress (mean normal)", "wall_stress.dynamic.mean_normal_stress", None),
    ("dead-zone boundary angle (deg)", "flow_pattern.boundary_angle", None),
    ("stagnant fraction", "flow_pattern.stagnant_fraction", None),
    ("FIFO index", "residence.fifo_index", None),
    ("segregation index (discharge)", "segregation.discharge.index", {"mixture-2d-ff"}),
    ("fines near the axis (static bed)", "segregation.static_bed.near_axis", {"mixture-2d-ff"}),
]
summaries = {(c, p, s): json.load(open(f"{out}/{c}-{p}-{s}/summary.json"))
             for c in cases for p in ("double", "mixed") for s in range(1, seeds + 1)}
print(f"{seeds} seeds in each precision; z = (mixed - double) / se of the difference\n")
print("| hopper | measurement | double (mean ± se) | mixed (mean ± se) | z |")
print("|---|---|---|---|---|")
compared = outside = 0
for case in cases:
    for label, path, only in quantities:
        if only and case not in only:
            continue
        values = {}
        for precision in ("double", "mixed"):
            try:
                values[precision] = [float(get(summaries[case, precision, s], path)) for s in range(1, seeds + 1)]
            except (KeyError, TypeError):
                values[precision] = []
        d, m = values["double"], values["mixed"]
        if len(d) < 2 or len(m) < 2 or any(math.isnan(x) for x in d + m):
            continue
        se_d, se_m = statistics.stdev(d) / math.sqrt(len(d)), statistics.stdev(m) / math.sqrt(len(m))
        se = math.hypot(se_d, se_m)
        z = (statistics.mean(m) - statistics.mean(d)) / se if se > 0 else 0.0
        compared += 1
        outside += abs(z) > 2
        print(f"| {case} | {label} | {statistics.mean(d):.4g} ± {se_d:.2g} | {statistics.mean(m):.4g} ± {se_m:.2g} | "
              f"{z:+.2f}{' **' if abs(z) > 2 else ''} |")
    verdicts = {p: [get(summaries[case, p, s], "flow_pattern.verdict") for s in range(1, seeds + 1)]
                for p in ("double", "mixed")}
    counts = {p: ", ".join(f"{v} {verdicts[p].count(v)}" for v in sorted(set(verdicts[p]))) for p in verdicts}
    print(f"| {case} | flow-pattern verdict | {counts['double']} | {counts['mixed']} | |")
# Under the hypothesis that the precisions are alike, |z| > 2 has probability 0.0455 each: of
# many measurements some lie beyond by chance alone (of 33, at least one with probability 79 %).
expected = 0.0455 * compared
print(f"\n{compared} measurements compared; {outside} with |z| > 2 (by chance alone about {expected:.1f} would be, "
      f"and at least one with probability {1 - 0.9545 ** compared:.0%})")
PY
