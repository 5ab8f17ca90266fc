#!/usr/bin/env python3
"""A sphere dropped onto a bed, with the engine alone (2D): a disc twice the grains' size hits a
settled bed of small discs at `speed`, digs a crater and comes to rest in it (or bounces out).
Drawn: the projectile's height and speed against time, the surface before and after, and the bed
coloured by how far each grain was thrown.

    /usr/bin/python3 examples/python/crater.py [--out results/python-crater] [--speed 15]
"""
# %% The scenario: a wide 2D box; grains of 0.45 to 0.6, the projectile of 1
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
parser.add_argument("--out", default="results/python-crater", type=pathlib.Path)
parser.add_argument("--speed", type=float, default=15.0, help="the projectile's speed at impact, sqrt(g sigma)")
args = parser.parse_args()
args.out.mkdir(parents=True, exist_ok=True)
started = time.perf_counter()

WIDTH = 36
scenario = hopperdem.Scenario.from_dict({
    "simulation.dimension": 2, "container.kind": "box", "box.width": WIDTH, "box.height": 30,
    "particles.polydispersity": 0.55,    # diameters from 0.45 (the grains) to 1 (the projectile)
    "fill.initial_speed": args.speed,    # the time step is checked for an impact at this speed
    "contact.normal_damping": 0.3, "time.step": 1e-5})
scenario.set("time.step", 0.9 * scenario.time_step_limit)  # the largest stable step, with a margin
engine = hopperdem.Engine(scenario)

# %% The bed, settled
bed = beds.settle(engine, WIDTH, layers=16, diameters=(0.45, 0.6))
rows = engine.rows(bed)
before = engine.positions[rows].copy()
xs = np.arange(-WIDTH / 2 + 1, WIDTH / 2 - 1, 0.5)
surface_before = np.array([beds.surface(engine, rows, x, reach=0.5) for x in xs])
top = beds.surface(engine, rows, 0.0, reach=3.0)
print(f"{len(bed)} discs settled at t = {engine.time:.1f}, the surface at y = {top:.2f}")

# %% The drop: the projectile starts just above the surface at the impact speed
ball = engine.add_particles([[0.0, top + 0.6]], 1.0, velocity=[0, -args.speed])[0]
track = []


def follow(engine):
    row = engine.rows([ball])[0]
    track.append((engine.time, engine.positions[row][1], engine.velocities[row][1]))


t0 = engine.time
engine.step(int(6.0 / engine.time_step), callback=follow, every=50)
track = np.array(track)
track[:, 0] -= t0
lowest = track[:, 1].min() - 0.5
rows = engine.rows(bed)
after = engine.positions[rows]
surface_after = np.array([beds.surface(engine, rows, x, reach=0.5) for x in xs])
crater = np.interp(0.0, xs, surface_before) - np.interp(0.0, xs, surface_after)
thrown = np.linalg.norm(after - before, axis=1)
near = np.abs(xs) < 8  # the rim, beside the crater
rim = xs[near][np.argmax((surface_after - surface_before)[near])]
print(f"penetration: the ball's bottom {top - lowest:.2f} below the surface; crater {crater:.2f} deep, "
      f"its rim at x = {abs(rim):.1f}; {np.sum(thrown > 1)} grains moved more than 1")

# %% The picture
fig = plt.figure(figsize=(12, 6.5))
bed_ax = fig.add_subplot(2, 1, 1)
discs = EllipseCollection(engine.diameters[rows], engine.diameters[rows], 0, units="xy", offsets=after,
                          offset_transform=bed_ax.transData, cmap="magma_r", array=np.minimum(thrown, 3),
                          linewidths=0)
bed_ax.add_collection(discs)
row = engine.rows([ball])[0]
bed_ax.add_patch(plt.Circle(engine.positions[row], 0.5, color="tab:blue"))
bed_ax.plot(xs, surface_before, color="0.5", lw=1, label="surface before")
bed_ax.plot(xs, surface_after, color="tab:green", lw=1, label="after")
bed_ax.set_xlim(-WIDTH / 2, WIDTH / 2)
bed_ax.set_ylim(0, top + 3)
bed_ax.set_aspect("equal")
bed_ax.legend(loc="upper right")
fig.colorbar(discs, ax=bed_ax, label="how far each grain moved (σ)", fraction=0.02)
bed_ax.set_title(f"a disc of 1 dropped at {args.speed:g} √(gσ) into {len(bed)} grains of 0.45–0.6")
height_ax = fig.add_subplot(2, 2, 3)
height_ax.plot(track[:, 0], track[:, 1] - 0.5 - top)
height_ax.axhline(0, color="0.6", lw=0.5)
height_ax.set_xlabel("time after impact (√(σ/g))")
height_ax.set_ylabel("ball's bottom above the surface (σ)")
speed_ax = fig.add_subplot(2, 2, 4)
speed_ax.plot(track[:, 0], track[:, 2])
speed_ax.axhline(0, color="0.6", lw=0.5)
speed_ax.set_xlabel("time after impact (√(σ/g))")
speed_ax.set_ylabel("ball's vertical velocity (√(gσ))")
fig.tight_layout()
fig.savefig(args.out / "crater.png", dpi=110)
with open(args.out / "crater.json", "w") as f:
    json.dump({"grains": len(bed), "surface": top, "penetration": top - lowest, "crater_depth": crater,
               "rim": abs(float(rim)), "track": track.tolist()}, f)
print(f"wrote {args.out / 'crater.png'} in {time.perf_counter() - started:.0f} s")
