"""What the engine examples share: a bed of grains poured into a box and left to settle.

    engine = hopperdem.Engine(scenario)
    ids = beds.settle(engine, width=12, depth=12, layers=8)
"""
import numpy as np


def lattice(width, depth, layers, dimension, spacing=1.1, bottom=0.6):
    """Sites of a square lattice filling the box's floor, `layers` high (2D: depth unused)."""
    across = np.arange(-width / 2 + spacing / 2, width / 2 - spacing / 2 + 1e-9, spacing)
    heights = bottom + spacing * np.arange(layers)
    if dimension == 2:
        return np.array([[x, z] for z in heights for x in across])
    deep = np.arange(-depth / 2 + spacing / 2, depth / 2 - spacing / 2 + 1e-9, spacing)
    return np.array([[x, y, z] for z in heights for y in deep for x in across])


def settle(engine, width, depth=0.0, layers=6, diameters=(0.9, 1.0), seed=1, until=1e-4, longest=30.0):
    """Sites of a jittered lattice 1.1 of the largest diameter apart get spheres (discs in 2D) of
    diameters drawn uniformly in `diameters`, which fall and settle until their kinetic energy per
    particle is below `until` (mg sigma), at most `longest` time units. Returns their ids."""
    rng = np.random.default_rng(seed)
    spacing = 1.1 * diameters[1]
    sites = lattice(width, depth, layers, engine.dimension, spacing, bottom=0.6 * diameters[1])
    gap = spacing - diameters[1]
    sites[:, :-1] += rng.uniform(-gap / 2, gap / 2, sites[:, :-1].shape)
    ids = engine.add_particles(sites, rng.uniform(*diameters, len(sites)))
    steps = int(0.5 / engine.time_step)
    while engine.time < longest:
        engine.step(steps)
        energy = engine.energy()
        if (energy["translational"] + energy["rotational"]) / len(ids) < until and engine.time > 2.0:
            break
    return ids


def surface(engine, rows, x, reach=1.0):
    """The bed's surface height near x (within `reach` along the first axis): the mean over unit
    columns of the highest grain top in each."""
    p, d = engine.positions[rows], engine.diameters[rows]
    near = np.abs(p[:, 0] - x) < reach
    columns = np.floor(p[near, :-1]).astype(int)
    tops = {}
    for column, top in zip(map(tuple, columns), p[near, -1] + d[near] / 2):
        tops[column] = max(tops.get(column, -np.inf), top)
    return float(np.mean(list(tops.values()))) if tops else 0.0
