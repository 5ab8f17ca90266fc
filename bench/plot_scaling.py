#!/usr/bin/python3
"""Cost per particle-step against N, from bench_runs' CSV (BM_Hopper<3>/N/threads/precision rows).

    /usr/bin/python3 bench/plot_scaling.py bench/results/runs.csv docs/img/scaling.png

Draws microseconds per particle-step (wall time / particles / steps, the same 200 steps after
the same 200 at every N) for each thread count and precision (0 double, 1 mixed; rows without
the field are double); prints the table it drew, with the share of
the pair forces and the contacts per particle. Where a configuration was run more than once
(--benchmark_repetitions), the fastest run counts: the machine is shared.
"""
import csv
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(source, target):
    fastest = {}
    for row in csv.DictReader(open(source)):
        match = re.match(r'"?BM_Hopper<3>/(\d+)/(\d+)(?:/(\d))?/iterations:1/real_time"?$', row["name"])
        if not match or not row.get("particle_steps_per_second"):
            continue  # another benchmark, or a repetitions aggregate (mean, median, ...)
        precision = "mixed" if match.group(3) == "1" else "double"
        key = (int(match.group(2)), precision), int(match.group(1))
        point = (1e6 / float(row["particle_steps_per_second"]), float(row["pair_share"]),
                 float(row["contacts_per_particle"]))
        if key not in fastest or point[0] < fastest[key][0]:
            fastest[key] = point
    series = {}
    for (line, n), point in fastest.items():  # line: (threads, precision)
        series.setdefault(line, []).append((n, *point))
    figure, axes = plt.subplots(figsize=(6.4, 4.2))
    print(f"{'N':>9s} {'threads':>7s} {'precision':>9s} {'us/particle-step':>17s} {'pair share':>10s} "
          f"{'contacts/particle':>17s}")
    for (threads, precision), points in sorted(series.items()):
        points.sort()
        axes.plot([p[0] for p in points], [p[1] for p in points], "o-" if precision == "double" else "s--",
                  label=f"{threads} thread(s), {precision}")
        for n, cost, share, contacts in points:
            print(f"{n:9d} {threads:7d} {precision:>9s} {cost:17.4f} {share:10.2f} {contacts:17.2f}")
    axes.set_xscale("log")
    axes.set_ylim(bottom=0)
    axes.set_xlabel("spheres N (packed 3D hopper, B = 9, D and height scaled as N^(1/3))")
    axes.set_ylabel("wall time per particle-step (µs)")
    axes.set_title("hopperdem: cost per particle-step against N (CI + Mindlin)")
    axes.grid(True, which="both", alpha=0.3)
    axes.legend()
    figure.tight_layout()
    figure.savefig(target, dpi=120)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
