#!/usr/bin/env python3
"""A bed from Python, notebook style: fill a 2D hopper, look at the static bed at t_open (the
discs coloured by their speed, the force chains drawn as lines as thick as the normal force),
then discharge a while and look again.

    /usr/bin/python3 examples/python/plot_bed.py [SCENARIO] [--out results/python-bed]
"""
# %% The scenario: Fig. 6's 2D funnel-flow hopper (any 2D scenario will do)
import argparse
import pathlib

import numpy as np
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.collections import EllipseCollection, LineCollection

import hopperdem

HERE = pathlib.Path(__file__).resolve().parent
parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
parser.add_argument("scenario", nargs="?", default=HERE.parent / "paper-2d-ff.toml")
parser.add_argument("--out", default="results/python-bed", type=pathlib.Path)
args = parser.parse_args()

scenario = hopperdem.Scenario.load(args.scenario)
if scenario.dimension != 2:
    raise SystemExit(f"{args.scenario}: plot_bed.py draws 2D beds (simulation.dimension = 2)")
opening = scenario["time.open"]
sim = hopperdem.Simulation(scenario)
print(sim)


# %% A picture of the bed as it stands
def draw(ax, sim, title):
    p, c = sim.particles, sim.contacts  # read-only views of the engine's arrays
    speed = np.linalg.norm(p.velocity, axis=1)
    discs = EllipseCollection(p.diameter, p.diameter, 0, units="xy", offsets=p.position,
                              offset_transform=ax.transData, cmap="viridis", array=speed, linewidths=0)
    ax.add_collection(discs)
    # force chains: each pair contact from centre to centre, as thick as its normal force
    pairs = c[~c["wall"]]
    order = np.argsort(p.id)
    rows_a = order[np.searchsorted(p.id, pairs["a"], sorter=order)]
    rows_b = order[np.searchsorted(p.id, pairs["b"], sorter=order)]
    segments = np.stack([p.position[rows_a], p.position[rows_b]], axis=1)
    force = pairs["normal_force"]
    chains = LineCollection(segments, linewidths=2.5 * force / max(force.max(), 1e-12), colors="firebrick")
    ax.add_collection(chains)
    ax.autoscale_view()
    ax.set_aspect("equal")
    ax.set_title(f"{title}, t = {sim.time:.1f}\n{len(p)} discs, {len(pairs)} contacts", fontsize=10)
    plt.colorbar(discs, ax=ax, label="speed", shrink=0.8)


# %% Fill and settle, then the static bed
sim.run_until(time=opening)
fig, axes = plt.subplots(1, 2, figsize=(8, 7), sharey=True)
draw(axes[0], sim, "static bed")

# %% Discharge for a fifth of the time left, then the flowing bed
sim.run_until(time=opening + 0.2 * (scenario["time.stop"] - opening))
draw(axes[1], sim, "discharging")
args.out.mkdir(parents=True, exist_ok=True)
fig.tight_layout()
fig.savefig(args.out / "bed.png", dpi=110)
print(f"{sim}\nwrote {args.out / 'bed.png'}")
