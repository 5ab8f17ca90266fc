"""What every figure draws with: the shared axis labels, a figure of panels, the container's
walls, discs of a cross-section, and writing a picture without leaving half a file."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import matplotlib.pyplot as plt
from matplotlib.collections import PatchCollection
from matplotlib.patches import Circle

from . import geometry
from .reader import Run, Table

LABEL_COLOURS = {"fill": "tab:blue", "settle": "tab:purple", "static": "tab:orange", "discharge": "tab:green"}
TIME_AXIS = "time [√(σ/g)]"
HEIGHT_AXIS = "height [σ]"
RATE_AXIS = "W [m/√(σ/g)]"
FORCE_UNIT = "mg"
SPEED_AXIS = "|v| [√(gσ)]"


def save_figure(fig, path: Path, dpi: int) -> None:
    """Writes the picture beside its name and renames it over, so no half-written file is left."""
    path = Path(path)
    temporary = path.with_name(f"{path.name}.tmp.{os.getpid()}")  # the pattern hopperdem clears after a crash
    fig.savefig(temporary, dpi=dpi, format=path.suffix.lstrip("."))
    os.replace(temporary, path)


def figure(panels: int, title: str, size=(4.8, 4.0), colour_bar: bool = False, **subplot_options):
    """A figure of `panels` axes in one row, each about size (inches), with a title, laid out
    automatically; colour_bar leaves room for one colour bar on the right."""
    width = size[0] * panels + (1.0 if colour_bar else 0.0)
    fig, axes = plt.subplots(1, panels, figsize=(width, size[1]), squeeze=False,
                             constrained_layout=True, **subplot_options)
    fig.suptitle(title)
    return fig, list(axes[0])


def draw_hopper(ax, run: Run, top: float | None = None) -> None:
    """The walls in the (lateral, height) plane: a mesh container's cut by y = 0 (its gate
    dotted), else the analytic hopper's outline."""
    for points, gate in geometry.walls(run, top):
        ax.plot(points[:, 0], points[:, 1], color="0.6" if gate else "k", linestyle=":" if gate else "-",
                linewidth=1.5)


def draw_transition(ax, run: Run, horizontal: bool = True) -> None:
    """Mark the transition height (top of the converging section) as a dotted line."""
    transition = geometry.transition_height(run)
    if transition:
        line = ax.axhline if horizontal else ax.axvline
        line(transition, color="0.5", linestyle=":", linewidth=1, label="transition height")


def section_discs(run: Run, particles: Table):
    """(lateral, height, radius, speed) of the discs of a cross-section: in 2D every disc;
    in 3D the spheres cut by the plane y = 0, with their sliced radius √(r² − y²)."""
    radius = particles.num("diameter") / 2
    lateral, height = particles.num("x"), particles.num(run.height)
    velocity = [particles.num(c) for c in (("vx", "vy", "vz") if run.dim == 3 else ("vx", "vy"))]
    speed = np.sqrt(sum(v ** 2 for v in velocity))
    if run.dim == 3:
        y = particles.num("y")
        cut = np.abs(y) < radius
        return lateral[cut], height[cut], np.sqrt(radius[cut] ** 2 - y[cut] ** 2), speed[cut]
    return lateral, height, radius, speed


def draw_discs(ax, lateral, height, radius, values=None, **style) -> PatchCollection:
    circles = [Circle((x, h), r) for x, h, r in zip(lateral, height, radius)]
    collection = PatchCollection(circles, **style)
    if values is not None:
        collection.set_array(np.asarray(values))
    ax.add_collection(collection)
    return collection


def view_box(run: Run, lateral, height, radius, bed_only: bool = False):
    """(x_min, x_max, h_min, h_max) holding all discs and the hopper's width, and also the
    hopper's full height unless bed_only; with a small margin."""
    xs = [lateral - radius, lateral + radius]
    hs = [height - radius, height + radius]
    for wall, _ in geometry.walls(run, float(np.max(height + radius)) if len(height) else None):
        xs.append(wall[:, 0])
        if not bed_only or not len(height):
            hs.append(wall[:, 1])
    x, h = np.concatenate(xs), np.concatenate(hs)
    margin = 0.03 * max(np.ptp(x), np.ptp(h), 1.0)
    return x.min() - margin, x.max() + margin, h.min() - margin, h.max() + margin


def frame(ax, run: Run, box) -> None:
    """Equal-aspect axes limited to box (from view_box), with axis labels."""
    ax.set_xlim(box[0], box[1])
    ax.set_ylim(box[2], box[3])
    ax.set_aspect("equal")
    ax.set_xlabel(f"{'x' if run.dim == 2 else 'x (slice |y| < r)'} [σ]")
    ax.set_ylabel(HEIGHT_AXIS)


def panel_size(box, width: float = 3.6) -> tuple[float, float]:
    """(width, height) in inches of one equal-aspect panel showing box, plus room for titles."""
    aspect = (box[3] - box[2]) / (box[1] - box[0])
    return width, float(np.clip(width * aspect, 2.5, 8.0)) + 0.9


def arch_label(arch: dict) -> str:
    """What summary.json's arch is: a cohesive arch (B/d above the free-flowing critical ratio)
    or a free-flowing clog's."""
    kind = "cohesive arch" if arch.get("cohesive") else "arch (clog)"
    ratio = arch.get("orifice_ratio")
    return kind + (f", B/d = {ratio:.3g}" if isinstance(ratio, (int, float)) else "")


def draw_arch(ax, run: Run) -> bool:
    """The arch that stopped the flow (summary.json's "arch", issue 28): its span along x at the
    outlet plane with the crown's height above it, labelled; False when the run found none."""
    arch = run.get("arch")
    if not arch:
        return False
    low, high = arch.get("extent_x") or (-arch["span"] / 2, arch["span"] / 2)
    crown = arch["height"]
    colour = "magenta"
    ax.plot([low, low, high, high], [0.0, crown, crown, 0.0], color=colour, linewidth=1.6, linestyle="-",
            label=f"{arch_label(arch)}: span {arch['span']:.2f}σ, crown {crown:.2f}σ", zorder=5)
    ax.plot([0.5 * (low + high)], [crown], marker="v", color=colour, markersize=6, zorder=5)
    return True
