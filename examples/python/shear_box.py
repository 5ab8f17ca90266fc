#!/usr/bin/env python3
"""A direct shear box, with the engine alone (2D): grains in a split box of fixed discs, a lid held
at a normal stress by a servo written in Python, then the upper half of the box moved sideways at
constant speed. Drawn: the shear stress over the normal stress against the displacement, whose
peak and residual give the grains' angles of friction.

    /usr/bin/python3 examples/python/shear_box.py [--out results/python-shear-box] [--stress 20]
"""
# %% The scenario: a wide 2D box (the room the upper half moves in); the box itself is fixed discs
import argparse
import json
import math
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
parser.add_argument("--out", default="results/python-shear-box", type=pathlib.Path)
parser.add_argument("--stress", type=float, default=20.0, help="the normal stress, mg/sigma^2 (2D: per unit length)")
parser.add_argument("--shift", type=float, default=2.4, help="how far the upper half moves, sigma (a tenth of the box)")
parser.add_argument("--speed", type=float, default=0.1, help="its speed, sqrt(g sigma)")
args = parser.parse_args()
args.out.mkdir(parents=True, exist_ok=True)
started = time.perf_counter()

LENGTH, HEIGHT = 24.0, 16.0  # the sample's inner length, and its height before it is pressed
scenario = hopperdem.Scenario.from_dict({"simulation.dimension": 2, "container.kind": "box",
                                         "box.width": LENGTH + 4 * args.shift + 4, "box.height": HEIGHT + 16})
engine = hopperdem.Engine(scenario)

# %% The box: two columns of fixed discs of 1, touching, standing on the floor (split in two halves
# once the sample is pressed)
side = LENGTH / 2 + 0.5
heights = np.arange(0.5, HEIGHT + 10, 1.0)
walls = engine.add_particles([[x, y] for x in (-side, side) for y in heights], fixed=True)

# %% The grains, poured in and settled; then the lid on top of them
grains = beds.settle(engine, LENGTH, layers=int(1.35 * HEIGHT / 1.1))  # about HEIGHT once pressed
rows = engine.rows(grains)
highest = float(np.max(engine.positions[rows][:, 1] + engine.diameters[rows] / 2))
lid = engine.add_particles([[x, highest + 0.55] for x in np.arange(-LENGTH / 2 + 0.5, LENGTH / 2, 1.0)], fixed=True)
print(f"{len(grains)} grains settled at t = {engine.time:.1f}, the highest top at y = {highest:.2f}")
lid_weight = engine.masses[engine.rows(lid)].sum()
normal_target = args.stress * LENGTH


# %% The servo: the lid comes down until the grains push back with the normal force asked for
def lid_force(engine):
    """The grains' force on the lid (its forces less its weight)."""
    return engine.forces[engine.rows(lid)].sum(axis=0) + [0, lid_weight]


def servo(engine, sideways=0.0):
    push = lid_force(engine)[1]
    down = float(np.clip(0.5 * (push - normal_target) / normal_target, -0.5, 0.5))
    engine.set_velocities(lid, velocity=[[sideways, down]] * len(lid))
    return push


engine.step(int(8.0 / engine.time_step), callback=servo, every=20)
sample = engine.positions[engine.rows(lid)][0, 1] - 0.5
split = round(sample / 2)  # between two discs of the walls: the plane the halves slide along
upper = walls[engine.positions[engine.rows(walls)][:, 1] > split]
# Ledges along the split, outside the box, that keep the grains in as the halves part: the lower
# half's on the right (under the upper half's overhang), the upper half's on the left (over the
# lower half's uncovered end)
reach = np.arange(1, math.ceil(args.shift) + 2)
ledges = engine.add_particles([[side + k, split - 0.5] for k in reach], fixed=True)
upper = np.concatenate([upper, engine.add_particles([[-side - k, split + 0.5] for k in reach], fixed=True)])
walls = np.concatenate([walls, ledges, upper[-len(reach):]])
print(f"consolidated: normal force {lid_force(engine)[1]:.0f} mg of {normal_target:.0f}, the sample {sample:.1f} high, "
      f"split at {split}")

# %% Shear: the upper half and the lid move at `speed`; the grains' push against them is the shear force
engine.set_velocities(upper, velocity=[[args.speed, 0.0]] * len(upper))
history = []


def shear(engine):
    normal = servo(engine, sideways=args.speed)
    moving = engine.rows(np.concatenate([upper, lid]))
    resisting = -engine.forces[moving][:, 0].sum()
    history.append((args.speed * (engine.time - shear_start), resisting / LENGTH, normal / LENGTH))


shear_start = engine.time
engine.step(int(args.shift / args.speed / engine.time_step), callback=shear, every=20)
shift, tau, sigma = np.array(history).T
ratio = tau / sigma
window = 25  # callbacks: a running mean over half a grain's shift at the default speed
smooth = np.convolve(ratio, np.ones(window) / window, mode="valid")
smooth_shift = shift[window // 2:window // 2 + len(smooth)]
peak = float(smooth.max())
residual = float(ratio[shift > 0.75 * args.shift].mean())
phi_peak, phi_residual = math.degrees(math.atan(peak)), math.degrees(math.atan(residual))
print(f"peak tau/sigma {peak:.3f} (phi = {phi_peak:.1f} degrees), residual {residual:.3f} "
      f"(phi = {phi_residual:.1f} degrees); contact friction mu = {engine.settings['contact']['friction']}")

# %% The picture
fig, (curve, box) = plt.subplots(1, 2, figsize=(12, 4.5), gridspec_kw={"width_ratios": [1, 1.3]})
curve.plot(shift, ratio, lw=0.8, color="0.6", label="every 20 steps")
curve.plot(smooth_shift, smooth, lw=1.5, label="running mean")
curve.axhline(residual, ls="--", color="tab:green", label=f"residual: φ = {phi_residual:.1f}°")
curve.axhline(peak, ls=":", color="tab:red", label=f"peak: φ = {phi_peak:.1f}°")
curve.set_xlabel("shear displacement (σ)")
curve.set_ylabel("τ / σ_n")
curve.set_title(f"direct shear at σ_n = {args.stress:g} mg/σ, μ = {engine.settings['contact']['friction']}")
curve.legend(loc="lower right", fontsize=8)
p, d = engine.positions, engine.diameters
rows = engine.rows(grains)
speed = np.abs(engine.velocities[rows][:, 0])
discs = EllipseCollection(d[rows], d[rows], 0, units="xy", offsets=p[rows], offset_transform=box.transData,
                          cmap="viridis", array=np.minimum(speed / args.speed, 1.5), linewidths=0)
box.add_collection(discs)
frame = engine.rows(np.concatenate([walls, lid]))
box.add_collection(EllipseCollection(d[frame], d[frame], 0, units="xy", offsets=p[frame],
                                     offset_transform=box.transData, color="tab:red", linewidths=0))
box.set_xlim(-LENGTH / 2 - 3, LENGTH / 2 + args.shift + 3)
box.set_ylim(0, HEIGHT + 10)
box.set_aspect("equal")
fig.colorbar(discs, ax=box, label="grain's speed along x / the box's", fraction=0.03)
box.set_title("the box at the end (red: its fixed discs)")
fig.tight_layout()
fig.savefig(args.out / "shear_box.png", dpi=110)
with open(args.out / "shear_box.json", "w") as f:
    json.dump({"grains": len(grains), "stress": args.stress, "peak": peak, "residual": residual,
               "phi_peak": phi_peak, "phi_residual": phi_residual, "shift": shift.tolist(), "ratio": ratio.tolist()},
              f)
print(f"wrote {args.out / 'shear_box.png'} in {time.perf_counter() - started:.0f} s")
