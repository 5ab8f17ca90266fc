"""The container as the pictures draw it, in the (lateral, height) plane: the hopper's walls,
orifice, half-angle and transition height, and a mesh container's walls cut by y = 0. Each
dimension is summary.json's hopper block where it gives one (the transition height is derived
there), else run.json's resolved settings."""

from __future__ import annotations

import functools
import math
from pathlib import Path

import numpy as np

from .reader import Run, vtp_array


def hopper(run: Run, key: str, default=None):
    """hopper.KEY of the run: summary.json's, else the resolved setting's."""
    value = run.get("hopper", key)
    if value is None:
        value = run.setting("hopper", key)
    return default if value is None else value


def orifice(run: Run, default=None):
    return hopper(run, "orifice", default)


def half_angle(run: Run) -> float:
    """The wall's angle from the vertical; 90° is a flat bottom."""
    return hopper(run, "half_angle", 90.0)


def transition_height(run: Run) -> float | None:
    """The top of the converging section: where the wall leaves ±B/2 at the half-angle and
    reaches ±D/2 (0 for a flat bottom); None without D and B."""
    transition = run.get("hopper", "transition_height")
    if transition is not None:
        return transition
    diameter, width = hopper(run, "diameter"), orifice(run)
    if diameter is None or width is None:
        return None
    angle = half_angle(run)
    return 0.0 if angle >= 90 else (diameter - width) / 2 / math.tan(math.radians(angle))


def hopper_outline(run: Run, top: float | None = None) -> list[np.ndarray]:
    """The left and right wall of the hopper: from ±B/2 at height 0 to ±D/2 at the transition
    height, then vertical to the top (the hopper's height, else `top`, else D above the
    transition). For a flat bottom the transition height is 0 and the first segment is the base."""
    diameter, width = hopper(run, "diameter"), orifice(run)
    if diameter is None or width is None:
        return []
    transition = transition_height(run)
    top = hopper(run, "height", top if top is not None else transition + diameter)
    right = np.array([[width / 2, 0.0], [diameter / 2, transition], [diameter / 2, top]])
    return [right * [-1, 1], right]


@functools.lru_cache(maxsize=None)
def mesh_section(directory: Path) -> list[tuple[np.ndarray, int]]:
    """A mesh container's walls (walls.vtp) cut by the plane y = 0: one (2×2 array of (x, z)
    ends, surface index) per triangle the plane crosses; empty without walls.vtp."""
    path = directory / "walls.vtp"
    if not path.is_file():
        return []
    xml = path.read_text()
    points = vtp_array(xml, "Points", "<f8").reshape(-1, 3)
    corners = vtp_array(xml, "connectivity", "<i8").reshape(-1, 3)
    surface = vtp_array(xml, "surface", "<u8")
    section = []
    for triangle, index in zip(points[corners], surface):
        ends = []
        for a, b in ((0, 1), (1, 2), (2, 0)):
            # a hair off y = 0, so that no corner lies on the plane (meshes often have them there)
            ya, yb = triangle[a, 1] - 1e-9, triangle[b, 1] - 1e-9
            if (ya < 0) != (yb < 0):  # this edge crosses y = 0
                t = ya / (ya - yb)
                x = triangle[a] + t * (triangle[b] - triangle[a])
                ends.append((x[0], x[2]))
        if len(ends) == 2:
            section.append((np.array(ends), int(index)))
    return section


def walls(run: Run, top: float | None = None) -> list[tuple[np.ndarray, bool]]:
    """Every wall line as (points, is the gate): a mesh container's cut by y = 0, else the
    hopper's outline up to `top` where the hopper gives no height."""
    section = mesh_section(run.dir)
    if section:
        gate = run.get("container", "gate")
        return [(ends, index == gate) for ends, index in section]
    return [(wall, False) for wall in hopper_outline(run, top)]


def boundary_from_orifice(run: Run, angle: float, top: float) -> list[np.ndarray]:
    """The two lines from the orifice's edges (±B/2 at height 0) up to `top`, at `angle` from
    the horizontal and leaning outward: a dead zone's boundary."""
    edge = orifice(run, 0.0) / 2
    run_out = top / math.tan(math.radians(angle))
    return [np.array([[side * edge, 0.0], [side * (edge + run_out), top]]) for side in (-1, 1)]
