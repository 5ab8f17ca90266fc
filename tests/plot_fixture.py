#!/usr/bin/python3
"""Write a small synthetic hopperdem run directory, for testing scripts/plot_run.py without
a simulation.

Usage:
    /usr/bin/python3 tests/plot_fixture.py OUT_DIR [--dimension 2|3] [--particles N] [--flat]

OUT_DIR receives summary.json, timeseries.csv, discharge.csv, wall_stress.csv, slices.csv,
snapshots.csv and snapshots/{snapshot,contacts}_NNNNN.csv in the formats the simulator
writes: particles on a lattice at the bottom of the hopper, their lattice-neighbour and wall
contacts, a discharge record at a steady rate, Janssen-like wall stresses with theory columns
(some left empty) for the static and dynamic windows, and per-slice statistics computed from
the snapshots. Standard library only; the data are deterministic for a given --seed.
"""

from __future__ import annotations

import argparse
import base64
import csv
import json
import math
import random
import struct
from pathlib import Path

SPACING = 1.1          # lattice spacing [σ]
OPEN, STOP, FILL_END = 4.0, 26.0, 2.0
RATE = 3.0             # particles per time unit during discharge
MU_WALL = 0.5
DT_MAX = 0.05          # δ_max of the fake tangential displacements [σ]


class Hopper:
    """Outline: orifice B at height 0, widening at the half-angle to D at the transition
    height, then vertical walls to the top."""

    def __init__(self, diameter: float, orifice: float, half_angle: float, height: float):
        self.diameter, self.orifice, self.half_angle, self.height = diameter, orifice, half_angle, height
        self.transition = (0.0 if half_angle >= 90 else
                           (diameter - orifice) / 2 / math.tan(math.radians(half_angle)))

    def half_width(self, h: float) -> float:
        """Distance from the axis to the wall at height h (for a flat bottom: D/2)."""
        if h >= self.transition:
            return self.diameter / 2
        return self.orifice / 2 + (self.diameter - self.orifice) / 2 * h / self.transition


def write_csv(path: Path, header: list[str], rows) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(header)
        for row in rows:
            writer.writerow([_cell(v) for v in row])


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def lattice(hopper: Hopper, dim: int, count: int, rng: random.Random):
    """`count` particles {pos, d}: the lowest points of a square/cubic lattice inside the hopper
    (for a flat bottom the middle of the base is filled too)."""
    radius_max = SPACING / 2
    reach = int(hopper.diameter / 2 / SPACING) + 1
    candidates = []
    for k in range(0, 200):
        h = radius_max + 0.05 + k * SPACING
        for i in range(-reach, reach + 1):
            for j in (range(-reach, reach + 1) if dim == 3 else [0]):
                x, y = i * SPACING, j * SPACING
                lateral = math.hypot(x, y) if dim == 3 else abs(x)
                if lateral + radius_max <= hopper.half_width(h - radius_max):
                    candidates.append((h, lateral, x, y))
        if len(candidates) >= count:
            break
    candidates.sort()
    particles = []
    for h, _, x, y in candidates[:count]:
        d = rng.uniform(0.9, 1.0)
        pos = [x, y + (rng.uniform(-0.25, 0.25) if dim == 3 else 0.0), h] if dim == 3 else [x, h]
        particles.append({"pos": pos, "d": d})
    return particles


def particle_rows(particles, dim: int, velocity, rng: random.Random):
    """Rows of a particle CSV; velocity(pos) gives the translational velocity."""
    for n, p in enumerate(particles):
        v = velocity(p["pos"])
        if dim == 2:
            yield [n, *p["pos"], *v, rng.uniform(-0.1, 0.1), p["d"]]
        else:
            yield [n, *p["pos"], *v, *(rng.uniform(-0.1, 0.1) for _ in range(3)), p["d"]]


def contact_rows(particles, hopper: Hopper, dim: int, load_scale: float, rng: random.Random):
    """Pair contacts between lattice neighbours and wall contacts of particles next to a wall,
    with depth-dependent forces and random tangential displacements (20 % fully mobilised)."""
    top = max(p["pos"][-1] for p in particles)
    rows = []

    def displacement():
        direction = [rng.gauss(0, 1) for _ in range(dim)]
        norm = math.sqrt(sum(c * c for c in direction)) or 1.0
        length = DT_MAX if rng.random() < 0.2 else rng.uniform(0, DT_MAX)
        return [c / norm * length for c in direction], length / DT_MAX

    def add(kind, a, b, point):
        normal = load_scale * (1 + top - point[-1]) * rng.uniform(0.3, 1.7)
        dt, ratio = displacement()
        rows.append([kind, a, b, *point, normal, MU_WALL * normal * ratio, *dt, ratio])

    for a, p in enumerate(particles):
        for b in range(a + 1, len(particles)):
            q = particles[b]
            if math.dist(p["pos"], q["pos"]) < SPACING * 1.25:
                add("pair", a, b, [(u + v) / 2 for u, v in zip(p["pos"], q["pos"])])
        h = p["pos"][-1]
        lateral = math.hypot(p["pos"][0], p["pos"][1]) if dim == 3 else abs(p["pos"][0])
        if hopper.half_width(h) - lateral < p["d"] / 2 + 0.3 and lateral > 0:
            scale = hopper.half_width(h) / lateral
            point = [p["pos"][0] * scale, p["pos"][1] * scale, h] if dim == 3 else [p["pos"][0] * scale, h]
            add("wall", a, -1, point)
        if h - p["d"] / 2 < 0.3 and lateral > hopper.orifice / 2:
            add("wall", a, -2, [*p["pos"][:-1], 0.0])
    return rows


def slice_rows(index, time, label, particles, contacts, hopper: Hopper, dim: int):
    """Per-slice statistics (1σ slices) computed from one snapshot's particles and contacts."""
    top = max(p["pos"][-1] for p in particles) + 1
    rows = []
    low = 0.0
    while low < top:
        high = low + 1.0
        inside = [p for p in particles if low <= p["pos"][-1] < high]
        width = hopper.half_width((low + high) / 2)
        if dim == 2:
            solid = sum(math.pi * p["d"] ** 2 / 4 for p in inside) / (2 * width)
        else:
            solid = sum(math.pi * p["d"] ** 3 / 6 for p in inside) / (math.pi * width ** 2)
        height_column = 3 + dim - 1
        loads = [c[3 + dim] for c in contacts if low <= c[height_column] < high]
        pairs = sum(1 for c in contacts if c[0] == "pair" and low <= c[height_column] < high)
        coordination = 2 * pairs / len(inside) if inside else 0.0
        rows.append([index, time, label, low, high, len(inside), solid, len(loads), coordination,
                     sum(loads) / len(loads) if loads else 0.0, max(loads) if loads else 0.0])
        low = high
    return rows


def write_snapshots(out: Path, hopper: Hopper, dim: int, particles, rng: random.Random):
    """Snapshots 0 fill (no contacts), 1 static, 2 discharge, 3 unlabelled; returns slice rows."""
    n_gone = int(RATE * 4)
    lift = hopper.transition + 2.0
    fill = [{"pos": p["pos"][:-1] + [p["pos"][-1] + lift], "d": p["d"]} for p in particles]
    remaining = sorted(particles, key=lambda p: p["pos"][-1])[n_gone:]
    late = sorted(particles, key=lambda p: p["pos"][-1])[len(particles) * 3 // 4:]
    zero = [0.0] * dim

    def falling(pos):
        return [rng.gauss(0, 0.1) for _ in range(dim - 1)] + [-2.0 + rng.gauss(0, 0.1)]

    def settled(pos):
        return [rng.gauss(0, 1e-3) for _ in range(dim)]

    def flowing(pos):
        h = pos[-1]
        speed = 0.5 + 2.5 * math.exp(-h / 3)
        return [-c * 0.1 * speed for c in pos[:-1]] + [-speed]

    snapshots = [(0, 1.0, "fill", fill, falling, False),
                 (1, OPEN - 0.5, "static", particles, settled, True),
                 (2, OPEN + 4.0, "discharge", remaining, flowing, True),
                 (3, OPEN + 15.0, "", late, flowing, False)]
    header = (["id", "x", "y", "vx", "vy", "omega", "diameter"] if dim == 2 else
              ["id", "x", "y", "z", "vx", "vy", "vz", "wx", "wy", "wz", "diameter"])
    contact_header = (["kind", "a", "b", "x", "y", "normal_force", "tangential_force",
                       "dt_x", "dt_y", "dt_ratio"] if dim == 2 else
                      ["kind", "a", "b", "x", "y", "z", "normal_force", "tangential_force",
                       "dt_x", "dt_y", "dt_z", "dt_ratio"])
    index_rows, slices = [], []
    for index, time, label, group, velocity, with_contacts in snapshots:
        particle_file = f"snapshots/snapshot_{index:05d}.csv"
        write_csv(out / particle_file, header, particle_rows(group, dim, velocity, rng))
        contacts = contact_rows(group, hopper, dim, 1.0 if label == "static" else 0.6, rng) \
            if with_contacts else []
        contact_file = f"snapshots/contacts_{index:05d}.csv" if with_contacts else ""
        if with_contacts:
            write_csv(out / contact_file, contact_header, contacts)
        index_rows.append([index, time, "settle" if label == "static" else
                           ("fill" if label == "fill" else "discharge"), label, particle_file,
                           contact_file])
        slices += slice_rows(index, time, label, group, contacts, hopper, dim)
    write_csv(out / "snapshots.csv", ["index", "time", "phase", "label", "particles", "contacts"],
              index_rows)
    return slices


def wall_stress_rows(hopper: Hopper, dim: int, summary: dict, rng: random.Random):
    """Janssen-like stresses: static ≈ active prediction, dynamic ≈ passive near the
    transition; the wedge has no passive prediction and the base only a hydrostatic one."""
    theory = summary["theory"]["janssen"]
    rho, k_a, k_p = theory["bulk_density"], theory["k_active"], theory["k_passive"]
    fill_height = hopper.height * 0.8
    length = hopper.diameter / (4 if dim == 3 else 2) / MU_WALL

    def janssen(h, k):
        return rho * length * (1 - math.exp(-k * max(fill_height - h, 0) / length))

    def hydrostatic(h):
        return rho * max(fill_height - h, 0)

    sides = ["_left", "_right"] if dim == 2 else [""]
    vertical, converging = ("wall", "wedge") if dim == 2 else ("cylinder", "cone")
    rows = []
    for window in ("static", "dynamic"):
        for side in sides:
            bands = []
            if hopper.transition > 0:
                bands += [(converging + side, low, min(low + 1.5, hopper.transition))
                          for low in frange(0.0, hopper.transition, 1.5)]
            bands += [(vertical + side, low, min(low + 2.0, hopper.height))
                      for low in frange(hopper.transition, fill_height, 2.0)]
            for element, (patch, low, high) in enumerate(bands):
                h = (low + high) / 2
                area = (high - low) * (2 * math.pi * hopper.half_width(h) if dim == 3 else 1.0)
                if patch.startswith(vertical):
                    active, passive = janssen(h, k_a), janssen(h, k_p)
                else:
                    active = 1.5 * k_a * hydrostatic(h) + janssen(hopper.transition, k_a)
                    passive = None
                prediction = active if window == "static" or passive is None else \
                    active + (passive - active) * math.exp(-abs(h - hopper.transition) / 3)
                normal = prediction * rng.uniform(0.85, 1.15)
                tangential = MU_WALL * normal * (rng.uniform(0.6, 1.0) if window == "static"
                                                 else rng.uniform(0.9, 1.0))
                rows.append([window, patch, element, low, high, h, area, normal, tangential,
                             active, passive, hydrostatic(h)])
            if hopper.transition == 0:
                base = "base" + side
                for element, lateral in enumerate(frange(hopper.orifice / 2, hopper.diameter / 2, 1.0)):
                    area = 1.0 if dim == 2 else math.pi * ((lateral + 1) ** 2 - lateral ** 2)
                    normal = hydrostatic(0.0) * 0.4 * rng.uniform(0.8, 1.2)
                    rows.append([window, base, element, 0.0, 0.0, 0.0, area, normal,
                                 rng.uniform(-0.2, 0.2) * normal, None, None, hydrostatic(0.0)])
    return rows


def array(kind, name, components, fmt, values) -> str:
    """One DataArray as hopperdem writes them (base64 of a UInt64 byte count and the values)."""
    raw = struct.pack(f"<{len(values)}{fmt}", *values)
    data = base64.b64encode(struct.pack("<Q", len(raw)) + raw).decode()
    return (f'        <DataArray type="{kind}" Name="{name}" NumberOfComponents="{components}" '
            f'format="binary">{data}</DataArray>\n')


def write_fields_vti(path: Path, hopper: Hopper, dim: int, grid: str, bed: float, fraction: float) -> None:
    """A window's fields as hopperdem writes them: point data on an image, a 2D run's in the x–y
    plane, a 3D run's in x–z (an r–z map from r = 0); the bed below `bed` flows down into the
    orifice, and rests in the corners beside a flat bottom."""
    h = 0.5
    lateral = list(frange(h / 2 if grid == "axisymmetric" else -hopper.diameter / 2 + h / 2, hopper.diameter / 2, h))
    heights = list(frange(h / 2, hopper.height, h))
    columns = {name: [] for name in ("density", "solid_fraction", "velocity", "speed", "kinetic_stress",
                                     "contact_stress", "stress", "pressure", "shear_stress", "mobilised_friction",
                                     "boundary_force")}
    for z in heights:
        for x in lateral:
            inside = z < bed and abs(x) < hopper.half_width(z)
            dead = hopper.half_angle >= 90 and abs(x) - hopper.orifice / 2 > 1.5 * z
            nu = fraction if inside else 0.0
            speed = 0.0 if not inside else (1e-4 if dead else 0.3 + 1.5 * math.exp(-z / 3))
            vx = -0.1 * speed * x / max(abs(x) + z, 1.0)
            pressure = (bed - z) * fraction if inside else 0.0
            columns["density"].append(nu * 1.9)
            columns["solid_fraction"].append(nu)
            columns["velocity"] += [vx, 0.0, -speed] if dim == 3 else [vx, -speed, 0.0]
            columns["speed"].append(speed)
            for name in ("kinetic_stress", "contact_stress", "stress"):
                columns[name] += [pressure if i == j else 0.0 for i in range(3) for j in range(3)]
            columns["pressure"].append(pressure)
            columns["shear_stress"].append(0.3 * pressure)
            columns["mobilised_friction"].append(0.4 if inside else math.nan)
            columns["boundary_force"] += [0.0, 0.0, 0.0]
    nx, nz = len(lateral), len(heights)
    extent = f"0 {nx - 1} 0 {nz - 1} 0 0" if dim == 2 else f"0 {nx - 1} 0 0 0 {nz - 1}"
    origin = f"{lateral[0]} {h / 2} 0" if dim == 2 else f"{lateral[0]} 0 {h / 2}"
    body = "".join(array("Float64", name, len(values) // (nx * nz), "d", values) for name, values in columns.items())
    path.write_text('<?xml version="1.0"?>\n<VTKFile type="ImageData" version="1.0" byte_order="LittleEndian" '
                    f'header_type="UInt64">\n  <ImageData WholeExtent="{extent}" Origin="{origin}" '
                    f'Spacing="{h} {h} {h}">\n    <Piece Extent="{extent}">\n      <PointData>\n{body}'
                    "      </PointData>\n    </Piece>\n  </ImageData>\n</VTKFile>\n")


def write_walls_vtp(path: Path, hopper: Hopper, segments: int = 16) -> None:
    """The hopper as a mesh container's walls.vtp (binary arrays: base64 of a UInt64 byte count
    and the values): surface 0 the walls (rings at the outlet, the transition and the top),
    surface 1 the gate (a fan over the orifice)."""
    rings = [(hopper.orifice / 2, 0.0), (hopper.diameter / 2, hopper.transition), (hopper.diameter / 2, hopper.height)]
    def corner(radius, height, k):
        angle = 2 * math.pi * k / segments
        return (radius * math.cos(angle), radius * math.sin(angle), height)
    triangles, surface = [], []
    for (r0, z0), (r1, z1) in zip(rings, rings[1:]):
        for k in range(segments):
            a, b = corner(r0, z0, k), corner(r0, z0, k + 1)
            c, d = corner(r1, z1, k + 1), corner(r1, z1, k)
            triangles += [(a, b, c), (a, c, d)]
            surface += [0, 0]
    for k in range(segments):
        triangles.append(((0.0, 0.0, 0.0), corner(hopper.orifice / 2, 0.0, k), corner(hopper.orifice / 2, 0.0, k + 1)))
        surface.append(1)

    points = [x for t in triangles for corner_point in t for x in corner_point]
    n = len(triangles)
    path.write_text(
        '<?xml version="1.0"?>\n<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian" '
        'header_type="UInt64">\n  <PolyData>\n'
        f'    <Piece NumberOfPoints="{3 * n}" NumberOfVerts="0" NumberOfLines="0" NumberOfStrips="0" '
        f'NumberOfPolys="{n}">\n      <CellData>\n' + array("UInt64", "surface", 1, "Q", surface) +
        "      </CellData>\n      <Points>\n" + array("Float64", "Points", 3, "d", points) +
        "      </Points>\n      <Polys>\n" + array("Int64", "connectivity", 1, "q", list(range(3 * n))) +
        array("Int64", "offsets", 1, "q", [3 * (t + 1) for t in range(n)]) +
        "      </Polys>\n    </Piece>\n  </PolyData>\n</VTKFile>\n")


def repose_block(dim: int, time: float) -> dict:
    """summary.json's "repose" block as a heap of height 8 would give it: flanks at 30° and 34°
    (3D: eight sectors between them), each surface a bin per σ out to the walls at 6."""
    low, high, flanks = 1.6, 6.4, []
    for k in range(2 if dim == 2 else 8):
        direction = 360.0 * k / (2 if dim == 2 else 8)
        name = "right" if k == 0 else "left" if direction == 180.0 else f"sector_{direction:g}"
        slope = -math.tan(math.radians(30.0 + 4.0 * k / (1 if dim == 2 else 7)))
        distance = [b + 0.5 for b in range(6)]
        height = [min(8.0, 8.0 + slope * r) for r in distance]
        fit = [(r, h) for r, h in zip(distance, height) if low <= h <= high]
        flanks.append({"name": name, "direction": direction, "angle": math.degrees(math.atan(-slope)),
                       "slope": slope, "intercept": 8.0, "r2": 1.0, "points": len(fit), "toe": -8.0 / slope,
                       "wall_distance": 6.0, "height_at_wall": height[-1], "free_standing": False,
                       "distance": distance, "height": height})
    angles = [f["angle"] for f in flanks]
    mean = sum(angles) / len(angles)
    spread = math.sqrt(sum((a - mean) ** 2 for a in angles) / (len(angles) - 1))
    return {"time": time, "angle_left": next(f["angle"] for f in flanks if f["name"] == "left"),
            "angle_right": flanks[0]["angle"], "angle_mean": mean, "angle_spread": spread, "heap_height": 8.0,
            "free_standing": False, "fit_range": {"low": low, "high": high, "low_fraction": 0.2, "high_fraction": 0.8},
            "bin_width": 1.0, "particles": 60, "moving": 0, "flanks": flanks,
            "warnings": ["flank right: the fitted line meets the floor at 13.9, not a bin inside the wall at 6"]}


def drum_block(time: float) -> dict:
    """summary.json's "drum" block as a drum of R = 10 at Fr = 0.01 would give it: its surface at
    30° through the axis, the angle sampled about 30° ± 1°."""
    slope = -math.tan(math.radians(30.0))
    x = [-10.0 + b + 0.5 for b in range(20)]
    height = [max(0.5, 10.0 + slope * v) for v in x]
    times = [time - 5.0 + 0.25 * k for k in range(21)]
    angles = [30.0 + math.sin(k) for k in range(21)]
    mean = sum(angles) / len(angles)
    sd = math.sqrt(sum((a - mean) ** 2 for a in angles) / (len(angles) - 1))
    last = {"time": times[-1], "angle": 30.0, "slope": slope, "intercept": 10.0, "r2": 1.0, "fill_fraction": 0.5,
            "particles": 600, "points": 12, "chord": [-10.0, 10.0], "fit_range": [-6.0, 6.0], "x": x, "height": height}
    return {"radius": 10.0, "angular_velocity": 0.0316, "froude": 0.01, "angle_mean": mean, "angle_sd": sd,
            "samples": len(angles), "fill_fraction": 0.5, "full_speed": 5.0, "settle_turns": 0.25,
            "interval_turns": 0.01, "first_sample": times[0], "sample_interval": 0.25, "bin_width": 1.0,
            "fit_fraction": 0.6, "times": times, "angles": angles, "last": last, "warnings": []}


def frange(start: float, stop: float, step: float):
    value = start
    while value < stop - 1e-9:
        yield value
        value += step


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("out", type=Path, metavar="OUT_DIR")
    parser.add_argument("--dimension", type=int, choices=(2, 3), default=2)
    parser.add_argument("--particles", type=int, default=60)
    parser.add_argument("--flat", action="store_true", help="flat-bottomed hopper (half-angle 90°)")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--mesh", action="store_true", help="3D: as a mesh container (walls.vtp)")
    parser.add_argument("--arch", choices=("clog", "cohesive"),
                        help="summary.json has the arch that stopped the flow (a free-flowing clog's or a cohesive one)")
    args = parser.parse_args()
    dim, rng, out = args.dimension, random.Random(args.seed), args.out
    out.mkdir(parents=True, exist_ok=True)
    hopper = Hopper(12.0, 5.0, 90.0 if args.flat else 25.0, 24.0)
    particles = lattice(hopper, dim, args.particles, rng)
    masses = [p["d"] ** dim for p in particles]        # density 4/π (2D) or 6/π (3D)

    # discharge record: lowest particles first, at a steady rate after the outlet opens
    order = sorted(range(len(particles)), key=lambda i: particles[i]["pos"][-1])
    times = sorted(OPEN + 0.3 + k / RATE + rng.uniform(-0.15, 0.15) for k in range(len(order)))
    write_csv(out / "discharge.csv", ["id", "time", "mass", "inserted"],
              [[i, t, masses[i], FILL_END * i / len(particles)] for i, t in zip(order, times)])
    window = (OPEN + 2.0, OPEN + 2.0 + 0.6 * len(order) / RATE)
    in_window = sum(masses[i] for i, t in zip(order, times) if window[0] <= t < window[1])

    summary = {
        "dimension": dim,
        "discharge": {"mean_rate": in_window / (window[1] - window[0]),
                      "window": {"start": window[0], "end": window[1]},
                      "mass_inside_at_open": sum(masses)},
        "phases": {"fill_end": FILL_END, "open": OPEN, "stop": STOP},
        "hopper": {"diameter": hopper.diameter, "orifice": hopper.orifice,
                   "half_angle": hopper.half_angle, "height": hopper.height,
                   "transition_height": hopper.transition},
        # as the simulator writes them: Beverloo rates with the Rose-Tanaka factor applied
        "theory": {"beverloo": {"rate": RATE * 1.15, "rate_overlap_corrected": RATE * 1.05},
                   "rose_tanaka_factor": 1.0 if args.flat else 0.92,
                   "janssen": {"k_active": 0.33, "k_passive": 3.0,
                               "bulk_density": 0.8 if dim == 2 else 0.6}},
        "measurement": {"contact_region": {"lateral_max": 2.5, "height_min": 1.0,
                                           "height_max": 5.0}},
    }
    if args.mesh:
        summary["container"] = {"kind": "mesh", "shape": "cone", "gate": 1,
                                "surfaces": [{"name": "walls", "gate": False}, {"name": "gate", "gate": True}]}
        write_walls_vtp(out / "walls.vtp", hopper)
    grid = "plane" if dim == 2 else ("slice" if args.mesh else "axisymmetric")
    fraction = 0.8 if dim == 2 else 0.6
    summary["measurement"]["bulk_solid_fraction"] = fraction
    summary["fields"] = {"grid": grid, "width": 0.5, "spacing": 0.5, "samples": {"static": 8, "dynamic": 8}}
    for window in ("static", "dynamic"):
        write_fields_vti(out / f"fields_{window}.vti", hopper, dim, grid, 0.8 * hopper.height, fraction)
    flat = hopper.half_angle >= 90
    summary["flow_pattern"] = {
        "verdict": "funnel flow" if flat else "mass flow", "outlet_speed": 1.8, "stagnant_speed_fraction": 0.05,
        "stagnant_fraction": 0.1 if flat else 0.0, "dead_zone_height": 3.0 if flat else 0.0,
        "stagnant_wall_fraction": 0.15 if flat else 0.0,
        "stagnant_wall": [{"side": 1, "from": [hopper.diameter / 2 - 0.25, 0.25], "to": [hopper.diameter / 2 - 0.25, 3.0],
                           "length": 2.75}] if flat else [],
        "boundary_angle": 56.3 if flat else None, "rose_tanaka_beta": 45.0,
        "mass_flow_index": [{"height": 5.0, "index": 0.6}, {"height": 10.0, "index": 0.9}],
        "internal_friction_angle": 25.0, "internal_friction_angle_source": "measured",
        "wall_friction_angle": 16.7}
    if dim == 3 and not args.mesh:
        summary["flow_pattern"]["jenike"] = {"critical_half_angle": 36.5, "half_angle": hopper.half_angle,
                                             "verdict": "funnel flow" if hopper.half_angle > 36.5 else "mass flow"}
    summary["segregation"] = {  # as a 2:1 mixture would give it: fines first, then depleted
        "discharge": {"fines_species": 1, "fines_diameter": 0.9, "fines_mass_fraction": 0.3, "index": 0.2,
                      "index_of_random_order": 0.05,
                      "curve": [{"discharged_fraction": (b + 0.5) / 10, "fines_ratio": 1.3 - 0.06 * b} for b in range(10)]},
        "static_bed": {"fines_mass_fraction": 0.3, "near_axis": 1.2, "near_wall": 0.9, "lower_half": 1.0,
                       "upper_half": 1.0}}
    summary["repose"] = repose_block(dim, OPEN + 15.0)  # measured on the last snapshot
    summary["drum"] = drum_block(OPEN + 15.0)
    if args.arch:  # as the simulator writes it (issue 28), over the outlet of B = 5
        ratio = 5.0 if args.arch == "cohesive" else 2.0
        summary["arch"] = {"found": STOP - 1.0, "flow_stopped": STOP - 2.0, "remaining": len(particles) // 2,
                           "particles": [1, 2, 3], "count": 3, "span": 6.2, "extent_x": [-3.1, 3.1],
                           "height": 2.4, "orifice": hopper.orifice, "mean_diameter": hopper.orifice / ratio,
                           "orifice_ratio": ratio, "critical_ratio": 4.0 if dim == 2 else 4.94,
                           "cohesive": args.arch == "cohesive", "stopped_run": True}
        if dim == 3:
            summary["arch"].update({"span_y": 5.8, "extent_y": [-2.9, 2.9], "span_largest": 6.2})
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")

    rows, inside, discharged, k = [], len(particles), 0.0, 0
    for step in range(int(STOP / 0.25) + 1):
        t = step * 0.25
        while k < len(times) and times[k] <= t:
            inside, discharged, k = inside - 1, discharged + masses[order[k]], k + 1
        phase = "fill" if t < FILL_END else ("settle" if t < OPEN else "discharge")
        kinetic = 2.0 * len(particles) * math.exp(-t) if t < OPEN else 0.5 * inside
        rows.append([t, phase, inside, discharged, kinetic, 0.05 * kinetic, 2 * inside,
                     0.01 + 0.001 * rng.random(), 0.001 * step])
    write_csv(out / "timeseries.csv",
              ["time", "phase", "particles_inside", "discharged_mass", "kinetic_energy_translational",
               "kinetic_energy_rotational", "contacts", "largest_overlap", "wall_clock"], rows)

    write_csv(out / "wall_stress.csv",
              ["window", "patch", "element", "height_low", "height_high", "height", "area",
               "normal_stress", "tangential_stress", "theory_active", "theory_passive",
               "theory_hydrostatic"], wall_stress_rows(hopper, dim, summary, rng))
    write_csv(out / "slices.csv",
              ["index", "time", "label", "height_low", "height_high", "particles", "solid_fraction",
               "contacts", "coordination", "mean_normal_load", "max_normal_load"],
              write_snapshots(out, hopper, dim, particles, rng))
    print(f"wrote a synthetic {dim}D run ({len(particles)} particles) to {out}")


if __name__ == "__main__":
    main()
