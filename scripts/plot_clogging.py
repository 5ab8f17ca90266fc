#!/usr/bin/python3
"""The picture of a clogging study (`hopperdem study clogging`).

Usage: /usr/bin/python3 scripts/plot_clogging.py STUDY_DIR

Reads STUDY_DIR/clogging.json (one entry per orifice, and the two fits of the mean avalanche
size against R = B/d) and each run's clogs.csv. Writes STUDY_DIR/clogging.png: left, the share
of avalanches of size s or more against s, one curve per orifice on a log scale, with the
exponential tail fitted from the median up; right, the mean size against B/d (± one standard
error) with the power-law divergence A (R_c - R)^-gamma and the exponential growth
A exp(C R^D) drawn over it.
"""
import csv
import json
import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from plot_run import save_figure  # noqa: E402  (beside this script)


def avalanche_sizes(run_directory: Path):
    """The avalanche sizes of a run, less the first (from t_open)."""
    with open(run_directory / "clogs.csv", newline="") as handle:
        sizes = [int(row["avalanche"]) for row in csv.DictReader(handle)]
    return sizes[1:]


def main() -> int:
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 1
    directory = Path(sys.argv[1])
    report = json.loads((directory / "clogging.json").read_text())
    runs = [r for r in report["runs"] if "avalanches" in r and r["avalanches"]["count"] > 0]
    if not runs:
        print("no run with avalanches to draw", file=sys.stderr)
        return 1
    figure, (left, right) = plt.subplots(1, 2, figsize=(11, 4.5))
    colours = plt.cm.viridis([k / max(1, len(runs) - 1) * 0.85 for k in range(len(runs))])
    for run, colour in zip(runs, colours):
        sizes = sorted(avalanche_sizes(Path(run["directory"])))
        n = len(sizes)
        left.step(sizes, [(n - k) / n for k in range(n)], where="post", color=colour,
                  label=f"B/d = {run['orifice_ratio']:.2f} ({n})")
        tail = run["avalanches"]["exponential_tail"]
        if tail["scale"] and tail["from"] is not None:
            s0 = tail["from"]
            share = sum(1 for s in sizes if s >= s0) / n
            xs = [s0, sizes[-1]]
            left.plot(xs, [share * math.exp(-(x - s0) / tail["scale"]) for x in xs], "--", color=colour, lw=1)
    left.set_yscale("log")
    left.set_xlabel("avalanche size s (particles)")
    left.set_ylabel("share of avalanches of size s or more")
    left.set_title("avalanche sizes (dashed: exponential tail)")
    left.legend(fontsize=8)

    ratio = [r["orifice_ratio"] for r in runs]
    mean = [r["avalanches"]["mean"] for r in runs]
    error = [r["avalanches"]["standard_error"] or 0 for r in runs]
    right.errorbar(ratio, mean, yerr=error, fmt="o", color="k", label="measured")
    fits = report["fits"]
    lo, hi = min(ratio), max(ratio)
    span = hi - lo
    power = fits["power_law_divergence"]
    if power["diverges"]:
        top = min(power["critical_ratio"] - 1e-3 * span, hi + 0.5 * span)
        xs = [lo - 0.1 * span + (top - lo + 0.1 * span) * k / 200 for k in range(201)]
        right.plot(xs, [power["amplitude"] * (power["critical_ratio"] - x) ** -power["exponent"] for x in xs],
                   label=f"power law: R_c = {power['critical_ratio']:.2f}, γ = {power['exponent']:.2f}, "
                         f"R² = {power['r2']:.3f}")
    growth = fits["exponential_growth"]
    if growth["rate"] is not None and growth["amplitude"] is not None:
        xs = [lo - 0.1 * span + 1.6 * span * k / 200 for k in range(201)]
        right.plot(xs, [growth["amplitude"] * math.exp(growth["rate"] * x ** growth["power"]) for x in xs], "--",
                   label=f"exponential: C = {growth['rate']:.3g}, R² = {growth['r2']:.3f}")
    right.set_yscale("log")
    right.set_xlabel("B/d")
    right.set_ylabel("mean avalanche size ⟨s⟩")
    right.set_title(f"mean avalanche size ({report['dimension']}D)")
    right.legend(fontsize=8)
    figure.tight_layout()
    save_figure(figure, directory / "clogging.png", 120)
    return 0


if __name__ == "__main__":
    sys.exit(main())
