#!/usr/bin/python3
"""The pictures of a sweep (`hopperdem sweep`, and Fig. 16 of `hopperdem reproduce`).

Usage: /usr/bin/python3 scripts/plot_sweep.py SWEEP_DIR

Reads SWEEP_DIR/sweep.csv (one row per run: run, status, the varied settings — the columns
whose names hold a dot, such as hopper.orifice — then the summary's numbers) and
SWEEP_DIR/sweep.json (Beverloo fitted over each series of orifices). Writes
SWEEP_DIR/sweep_KEY.png for each varied KEY (its last part: sweep_orifice.png): the discharge
rate against that setting, one series per combination of the others, one panel per dimension,
with Beverloo's prediction (× Rose & Tanaka for converging hoppers) at each run's measured
density, and the fitted Beverloo line where the key is the orifice.
"""
import csv
import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from plot_run import save_figure  # noqa: E402  (beside this script)


def number(text: str):
    try:
        return float(text)
    except ValueError:
        return None


def main() -> int:
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 1
    directory = Path(sys.argv[1])
    with open(directory / "sweep.csv", newline="") as handle:
        rows = [row for row in csv.DictReader(handle) if row["status"] == "finished" and number(row["rate"])]
    fits = json.loads((directory / "sweep.json").read_text()).get("beverloo_fits", []) \
        if (directory / "sweep.json").is_file() else []
    if not rows:
        print("no finished run with a discharge rate", file=sys.stderr)
        return 1
    keys = [k for k in rows[0] if "." in k]
    dimensions = sorted({row["dimension"] for row in rows})
    for key in keys:
        others = [k for k in keys if k != key]
        fig, axes = plt.subplots(1, len(dimensions), figsize=(5.2 * len(dimensions), 4.2), squeeze=False,
                                 constrained_layout=True)
        for ax, dimension in zip(axes[0], dimensions):
            chosen = [r for r in rows if r["dimension"] == dimension]
            series = sorted({tuple(r[k] for k in others) for r in chosen})
            for index, label_values in enumerate(series):
                colour = f"C{index}"
                members = sorted((r for r in chosen if tuple(r[k] for k in others) == label_values),
                                 key=lambda r: number(r[key]) if number(r[key]) is not None else r[key])
                x = [number(r[key]) if number(r[key]) is not None else r[key] for r in members]
                label = ", ".join(f"{k.split('.')[-1]} = {v}" for k, v in zip(others, label_values)) or "runs"
                ax.plot(x, [float(r["rate"]) for r in members], "o", color=colour, label=f"simulated, {label}")
                predicted = [number(r.get("beverloo_rate", "")) for r in members]
                if all(v is not None for v in predicted):
                    ax.plot(x, predicted, "x:", color=colour, label="Beverloo (× Rose & Tanaka) at the run's density")
                fit = next((f for f in fits if str(f["dimension"]) == dimension.split(".")[0]
                            and all(f["settings"].get(k) == v for k, v in zip(others, label_values))), None)
                if key == "hopper.orifice" and fit and fit.get("coefficient"):
                    p = 2.5 if fit["dimension"] == 3 else 1.5
                    grid = [min(x) + (max(x) - min(x)) * t / 50 for t in range(51)]
                    line = [fit["coefficient"] * fit["bulk_density"] * max(b - fit["k"] * fit["mean_diameter"], 0) ** p
                            * fit["rose_tanaka_factor"] for b in grid]
                    ax.plot(grid, line, "--", color=colour,
                            label=f"Beverloo fit: C = {fit['coefficient']:.3g}, k = {fit['k']:.3g}, R² = {fit['r2']:.4f}")
            ax.set_title(f"{dimension.split('.')[0]}D hopper")
            ax.set_xlabel(key + (" [σ]" if key in ("hopper.orifice", "hopper.diameter") else
                                 " [°]" if key == "hopper.half_angle" else ""))
            ax.set_ylabel("discharge rate W [m/√(σ/g)]")
            ax.legend(fontsize="x-small")
            ax.grid(alpha=0.3)
        fig.suptitle(f"Discharge rate against {key}")
        path = directory / f"sweep_{key.split('.')[-1]}.png"
        save_figure(fig, path, dpi=110)
        plt.close(fig)
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
