#!/usr/bin/env python3
"""A Beverloo sweep from Python: the mean discharge rate at each orifice B, and Beverloo's C and k
fitted to them (what `hopperdem sweep --vary hopper.orifice=...` does, as a short script).

    /usr/bin/python3 examples/python/beverloo_sweep.py
    /usr/bin/python3 examples/python/beverloo_sweep.py SCENARIO --orifices 4,5,6 --set particles.count=300

Writes OUT/beverloo.json (each run's rate and the fit) and OUT/beverloo.png.
"""
import argparse
import json
import pathlib

import numpy as np

import hopperdem

HERE = pathlib.Path(__file__).resolve().parent


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("scenario", nargs="?", default=HERE.parent / "paper" / "fig16-2d-sweep.toml")
    parser.add_argument("--orifices", default="4,5,6,7,8", help="the orifices B, in sigma: a,b,c (three or more)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override a setting for every run (repeatable); the value is read as Python")
    parser.add_argument("--out", default="results/python-sweep", type=pathlib.Path)
    args = parser.parse_args()

    base = hopperdem.Scenario.load(args.scenario)
    for assignment in args.set:
        key, _, text = assignment.partition("=")
        try:
            value = eval(text, {})  # 300, 0.5, "hertz", [0, -1]
        except (NameError, SyntaxError):
            value = text  # a bare word: a string, as on the command line
        base.set(key, value)

    runs = []
    for orifice in (float(b) for b in args.orifices.split(",")):
        sim = hopperdem.Simulation(base.copy().set("hopper.orifice", orifice))
        summary = sim.run()
        rate = summary["discharge"]["mean_rate"]
        packing = summary["measurement"]["packing"]["overlap_corrected"]
        runs.append({"orifice": orifice, "rate": rate, "solid_fraction": packing,
                     "mean_diameter": summary["theory"]["beverloo"]["mean_diameter"],
                     "rose_tanaka": summary["theory"]["rose_tanaka_factor"],
                     "discharged": summary["particles"]["discharged"]})
        print(f"B = {orifice:5.2f}: rate {rate if rate is not None else float('nan'):.4g}, "
              f"solid fraction {packing:.3f}, {summary['particles']['discharged']} discharged", flush=True)

    measured = [r for r in runs if r["rate"]]
    dimension = base.dimension
    density = np.mean([r["solid_fraction"] for r in measured]) * hopperdem.particle_density(dimension)
    diameter = np.mean([r["mean_diameter"] for r in measured])
    fit = hopperdem.fit_beverloo(dimension, [r["orifice"] for r in measured], [r["rate"] for r in measured],
                                 bulk_density=density, diameter=diameter, rose_tanaka=measured[0]["rose_tanaka"])
    print(f"Beverloo: C = {fit['coefficient']:.3f}, k = {fit['k']:.3f} (R² {fit['r2']:.4f}) over {len(measured)} runs")

    args.out.mkdir(parents=True, exist_ok=True)
    report = {"scenario": str(args.scenario), "overrides": base.overrides, "dimension": dimension, "runs": runs,
              "fit": {**fit, "bulk_density": density, "mean_diameter": diameter}}
    (args.out / "beverloo.json").write_text(json.dumps(report, indent=2) + "\n")
    plot(args.out / "beverloo.png", measured, fit, dimension, density, diameter)
    print(f"wrote {args.out / 'beverloo.json'} and {args.out / 'beverloo.png'}")


def plot(path, runs, fit, dimension, density, diameter):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    p = 2.5 if dimension == 3 else 1.5
    b = np.array([r["orifice"] for r in runs])
    w = np.array([r["rate"] / r["rose_tanaka"] for r in runs])
    line = np.linspace(fit["k"] * diameter, b.max() * 1.05, 50)
    fig, ax = plt.subplots(figsize=(5, 4))
    ax.plot(b, w ** (1 / p), "o", label="runs")
    ax.plot(line, (fit["coefficient"] * density) ** (1 / p) * (line - fit["k"] * diameter), "-",
            label=f"Beverloo: C = {fit['coefficient']:.3f}, k = {fit['k']:.2f}")
    ax.set_xlabel("orifice B / σ")
    ax.set_ylabel(f"(W / F)$^{{1/{p:g}}}$")
    ax.set_title(f"{dimension}D discharge rate against the orifice")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)


if __name__ == "__main__":
    main()
