"""The container as the pictures draw it, in the (lateral, height) plane: the hopper's walls,
orifice, half-angle and transition height, and a mesh container's walls cut by y = 0. The
measures are run.json's "container" block, worked out once by the program
(geometry/container_geometry.*); a run folder written before it had one falls back to
summary.json's hopper block, else the resolved settings."""

from __future__ import annotations

import functools
import math
from pathlib import Path

import numpy as np

from .reader import Run, vtp_array


def measure(run: Run, key: str, default=None, container_key: str | None = None):
    """A measure of the container: run.json's container[CONTAINER_KEY] (default KEY), else
    summary.json's hopper[KEY], else the resolved setting hopper.KEY."""
    for value in (run.container.get(container_key or key), run.get("hopper", key), run.setting("hopper", key)):
        if value is not None:
            return value
    return default


def orifice(run: Run, default=None):
    return measure(run, "orifice", default, container_key="orifice_width")


def half_angle(run: Run) -> float:
    """The wall's angle from the vertical; 90° is a flat bottom."""
    return measure(run, "half_angle", 90.0)


def transition_height(run: Run) -> float | None:
    """The top of the converging section (0 for a flat bottom); None where the run gives none."""
    return measure(run, "transition_height")


def hopper_outline(run: Run, top: float | None = None) -> list[np.ndarray]:
    """The left and right wall of the hopper: run.json's outline (the right wall from the
    orifice's edge to the top) and its mirror image. An older run folder's: from ±B/2 at height 0
    to ±D/2 at the transition height, then vertical to the hopper's height, else `top`, else D
    above the transition."""
    if run.container.get("outline"):
        right = np.array(run.container["outline"], dtype=float)
        return [right * [-1, 1], right]
    diameter, width, transition = measure(run, "diameter"), orifice(run), transition_height(run)
    if diameter is None or width is None or transition is None:
        return []
    top = measure(run, "height", top if top is not None else transition + diameter)
    right = np.array([[width / 2, 0.0], [diameter / 2, transition], [diameter / 2, top]])
    return [right * [-1, 1], right]


def mesh_section(run: Run) -> list[tuple[np.ndarray, int]]:
    """A mesh container's walls cut by the plane y = 0; empty for the analytic containers, whose
    walls.vtp is for ParaView (their outline is drawn from their measures)."""
    return walls_section(run.dir) if run.get("container", "kind") == "mesh" else []


@functools.lru_cache(maxsize=None)
def walls_section(directory: Path) -> list[tuple[np.ndarray, int]]:
    """The triangles of walls.vtp cut by the plane y = 0: one (2×2 array of (x, z) ends,
    surface index) per triangle the plane crosses; empty without walls.vtp."""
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
    section = mesh_section(run)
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
