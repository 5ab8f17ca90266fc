#!/usr/bin/python3
"""Paper Fig. 16: discharge rate against orifice size, simulated and predicted.

Usage: /usr/bin/python3 scripts/plot_sweep.py SWEEP_CSV OUT_PNG

SWEEP_CSV (written by `hopperdem reproduce`) has the columns
dimension,half_angle,orifice,rate,beverloo: one row per run; beverloo is Beverloo's rate
(times Rose & Tanaka for converging hoppers) with the run's overlap-corrected bulk density.
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from plot_run import save_figure  # noqa: E402  (beside this script)


def main() -> int:
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        return 1
    with open(sys.argv[1], newline="") as handle:
        rows = [row for row in csv.DictReader(handle) if row["rate"] and row["beverloo"]]
    if not rows:
        print("no sweep data", file=sys.stderr)
        return 1
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2), constrained_layout=True)
    for ax, dimension in zip(axes, ("2", "3")):
        for angle, colour in (("90", "tab:blue"), ("19", "tab:red")):
            series = sorted((float(r["orifice"]), float(r["rate"]), float(r["beverloo"]))
                            for r in rows if r["dimension"] == dimension and r["half_angle"] == angle)
            if not series:
                continue
            orifice, rate, predicted = zip(*series)
            label = "FF (flat bottom)" if angle == "90" else f"MF (α = {angle}°)"
            ax.plot(orifice, rate, "o", color=colour, label=f"simulated, {label}")
            theory = "Beverloo" if angle == "90" else "Beverloo × Rose & Tanaka"
            ax.plot(orifice, predicted, "--", color=colour, label=f"{theory}, {label}")
        ax.set_title(f"{dimension}D hopper")
        ax.set_xlabel("orifice B [σ]")
        ax.set_ylabel("discharge rate W [m/√(σ/g)]")
        ax.legend(fontsize="small")
        ax.grid(alpha=0.3)
    fig.suptitle("Discharge rate against orifice size (paper Fig. 16)")
    save_figure(fig, sys.argv[2], dpi=110)
    print(f"wrote {sys.argv[2]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
