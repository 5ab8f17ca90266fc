#!/usr/bin/env python3
"""An indenter pushed at constant speed into a settled bed, with the engine alone: a flat circular
punch of fixed spheres comes down into a bed of spheres, and the force the bed puts on it is drawn
against its depth (the bearing resistance of the bed, growing with depth as its weight above does).

    /usr/bin/python3 examples/python/indenter.py [--out results/python-indenter] [--speed 0.2] [--depth 3]
"""
# %% The scenario: a box of spheres, the default contact (the paper's)
import argparse
import json
import pathlib
import time

import numpy as np
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.collections import EllipseCollection

import hopperdem
import beds

parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
parser.add_argument("--out", default="results/python-indenter", type=pathlib.Path)
parser.add_argument("--speed", type=float, default=0.2, help="the punch's speed, sqrt(g sigma)")
parser.add_argument("--depth", type=float, default=3.0, help="how deep it goes, sigma")
parser.add_argument("--radius", type=float, default=2.5, help="the punch's radius, sigma")
args = parser.parse_args()
args.out.mkdir(parents=True, exist_ok=True)
started = time.perf_counter()

WIDTH = 12
scenario = hopperdem.Scenario.from_dict({"simulation.dimension": 3, "container.kind": "box", "box.width": WIDTH,
                                         "box.depth": WIDTH, "box.height": 20})
engine = hopperdem.Engine(scenario)

# %% The bed: a lattice of spheres poured in and settled
bed = beds.settle(engine, WIDTH, WIDTH, layers=11)
rows = engine.rows(bed)
print(f"{len(bed)} spheres settled at t = {engine.time:.1f}")

# %% The punch: fixed spheres (no force moves them) on a hexagonal disc, moving down at `speed`
sites = [(0.0, 0.0)]
for ring in range(1, int(args.radius) + 1):
    for k in range(6 * ring):
        angle = 2 * np.pi * k / (6 * ring)
        sites.append((ring * np.cos(angle), ring * np.sin(angle)))
p, d = engine.positions[rows], engine.diameters[rows]
under = np.hypot(p[:, 0], p[:, 1]) < args.radius + 1
start = float(np.max(p[under, 2] + d[under] / 2)) + 0.55  # clear of the highest grain under it
punch = engine.add_particles([[x, y, start] for x, y in sites], 1.0, velocity=[0, 0, -args.speed], fixed=True)
weight = engine.masses[engine.rows(punch)].sum()  # gravity's share of its forces

# %% Push, reading the force every 20 steps in a callback
face, force = [], []


def measure(engine):
    rows = engine.rows(punch)
    face.append(engine.positions[rows][0, 2] - 0.5)
    force.append(engine.forces[rows][:, 2].sum() + weight)  # the bed's push, upwards
    touched = np.flatnonzero(force)
    return not (touched.size and face[touched[0]] - face[-1] >= args.depth)


engine.step(int(start / args.speed / engine.time_step), callback=measure, every=20)
face, force = np.array(face), np.array(force)
depth = face[np.flatnonzero(force)[0]] - face  # below where it first touched the bed

# %% The picture: force against depth, and the bed's side view at the end
in_bed = depth > 0
slope = np.polyfit(depth[in_bed], force[in_bed], 1)[0]
fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.2), gridspec_kw={"width_ratios": [1, 1.2]})
left.plot(depth, force, lw=1)
left.set_xlabel("depth of the punch's face below where it touched the bed (σ)")
left.set_ylabel("force of the bed on the punch (mg)")
left.set_title(f"flat punch, radius {args.radius:g}σ, at {args.speed:g} √(gσ)")
left.axhline(0, color="0.6", lw=0.5)
left.text(0.05, 0.92, f"mean slope {slope:.0f} mg/σ", transform=left.transAxes)
p, d, fixed = engine.positions, engine.diameters, engine.fixed
slab = np.abs(p[:, 1]) < 0.5
for chosen, style in ((slab & ~fixed, dict(cmap="viridis", array=np.linalg.norm(engine.velocities[slab & ~fixed], axis=1))),
                      (slab & fixed, dict(color="tab:red"))):
    right.add_collection(EllipseCollection(d[chosen], d[chosen], 0, units="xy", offsets=p[chosen][:, [0, 2]],
                                           offset_transform=right.transData, linewidths=0, **style))
right.set_xlim(-WIDTH / 2, WIDTH / 2)
right.set_ylim(0, start + 1)
right.set_aspect("equal")
right.set_xlabel("x (σ)")
right.set_ylabel("z (σ)")
right.set_title("|y| < 0.5 at the end (colour: speed; red: the punch)")
fig.tight_layout()
fig.savefig(args.out / "indenter.png", dpi=110)
with open(args.out / "indenter.json", "w") as f:
    json.dump({"particles": len(bed), "depth": depth.tolist(), "force": force.tolist(),
               "slope": slope}, f)
print(f"force at depth {depth[-1]:.2f}: {force[-1]:.1f} mg (slope {slope:.0f} mg/σ); "
      f"wrote {args.out / 'indenter.png'} in {time.perf_counter() - started:.0f} s")
