#!/usr/bin/python3
"""Plot one hopperdem run directory as PNG figures (the paper's Figs. 4, 6, 10, 11, 15).

Usage:
    /usr/bin/python3 scripts/plot_run.py RUN_DIR [--out DIR]

Writes into DIR (default RUN_DIR/plots/):

    discharge.png            Fig. 6c-d  discharged mass fraction and discharge rate W(t)
    wall_stress_static.png   Fig. 6a-b  wall stress vs height, static window
    wall_stress_dynamic.png  Fig. 6a-b  wall stress vs height, dynamic window
    cross_sections.png       Fig. 4     particles of the fill / static / discharge snapshots
    displacement_vectors.png Fig. 10a   tangential displacement vectors, static snapshot
    slice_load.png           Fig. 11    mean and largest normal contact force per slice
    dt_histogram.png         Fig. 15    histogram of |delta_t|/delta_max in the contact region
    solid_fraction.png                  solid fraction per slice
    residence_time.png                  residence time from t_open and from insertion: E(t), FIFO index, a map of the bed
    layers.png                          the static bed in coloured layers, followed to the later snapshots
    fields_static.png                   coarse-grained fields of the static window: speed with
    fields_dynamic.png                  streamlines, solid fraction, pressure, shear stress
    flow_pattern.png                    stagnant zone and verdict; Jenike's boundary with the run's point
    segregation.png                     a mixture's segregation curve (fines in the discharge) and its bed at t_open

One line is printed per figure written; a figure whose inputs are missing or empty is
skipped with a note. Exit status 0, or 1 when RUN_DIR or its summary.json is missing.

Needs only the standard library, numpy and matplotlib (Debian: python3-numpy,
python3-matplotlib); run it with Debian's /usr/bin/python3.
"""

from __future__ import annotations

import argparse
import base64
import csv
import functools
import json
import math
import os
import re
import sys
from pathlib import Path

import numpy as np
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (after the backend is chosen)
from matplotlib.cm import ScalarMappable  # noqa: E402
from matplotlib.collections import PatchCollection  # noqa: E402
from matplotlib.colors import Normalize  # noqa: E402
from matplotlib.patches import Circle, Rectangle  # noqa: E402

LABELS = ("fill", "static", "discharge")
LABEL_COLOURS = {"fill": "tab:blue", "static": "tab:orange", "discharge": "tab:green"}
TIME_AXIS = "time [√(σ/g)]"
HEIGHT_AXIS = "height [σ]"
RATE_AXIS = "W [m/√(σ/g)]"
FORCE_UNIT = "mg"
SPEED_AXIS = "|v| [√(gσ)]"
# (line style, label) of the theory columns of wall_stress.csv
THEORIES = (("theory_active", "-", "A (active)"),
            ("theory_passive", "--", "P (passive)"),
            ("theory_hydrostatic", ":", "H (hydrostatic)"))
# marker and colour per kind of wall patch; "_left" is filled, "_right" open
PATCH_KINDS = {"wall": ("o", "tab:blue"), "cylinder": ("o", "tab:blue"),
               "wedge": ("^", "tab:red"), "cone": ("^", "tab:red"),
               "base": ("s", "tab:green")}
PATCH_ORDER = ("wall_left", "wall_right", "cylinder", "wedge_left", "wedge_right", "cone",
               "base_left", "base_right", "base")


def save_figure(fig, path: Path, dpi: int) -> None:
    """Writes the picture beside its name and renames it over, so no half-written file is left."""
    path = Path(path)
    temporary = path.with_name(f"{path.name}.tmp.{os.getpid()}")  # the pattern hopperdem clears after a crash
    fig.savefig(temporary, dpi=dpi, format=path.suffix.lstrip("."))
    os.replace(temporary, path)


class Missing(Exception):
    """A figure's inputs are absent or empty: the figure is skipped with this message."""


# --------------------------------------------------------------------------- data access

class Table:
    """The columns of one CSV file as numpy arrays of strings, with float views on demand."""

    def __init__(self, name: str, columns: dict[str, np.ndarray]):
        self.name = name
        self._raw = columns
        self._numbers: dict[str, np.ndarray] = {}

    def __len__(self) -> int:
        return len(next(iter(self._raw.values()))) if self._raw else 0

    @property
    def columns(self) -> list[str]:
        return list(self._raw)

    def has(self, *columns: str) -> bool:
        return all(c in self._raw for c in columns)

    def require(self, *columns: str) -> "Table":
        absent = [c for c in columns if c not in self._raw]
        if absent:
            raise Missing(f"{self.name} lacks column(s) {', '.join(absent)}")
        return self

    def text(self, column: str) -> np.ndarray:
        return self._raw[column]

    def num(self, column: str) -> np.ndarray:
        """The column as floats; empty or unparsable cells are NaN."""
        if column not in self._numbers:
            self._numbers[column] = np.array([_to_float(v) for v in self._raw[column]], dtype=float)
        return self._numbers[column]

    def select(self, mask: np.ndarray) -> "Table":
        return Table(self.name, {c: v[mask] for c, v in self._raw.items()})


def _to_float(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        return math.nan


def read_table(path: Path, name: str) -> Table:
    """Read a CSV file with a header line; Missing if it is absent or has no data rows."""
    if not path.is_file():
        raise Missing(f"{name} not found")
    with open(path, newline="") as stream:
        reader = csv.DictReader(stream)
        rows = list(reader)
        fields = [f for f in (reader.fieldnames or []) if f]
    if not rows:
        raise Missing(f"{name} has no data rows")
    return Table(name, {f: np.array([(row.get(f) or "").strip() for row in rows], dtype=str)
                        for f in fields})


class Run:
    """One run directory: summary.json, cached CSV tables and the notes of the current figure."""

    def __init__(self, directory: Path, summary: dict):
        self.dir = directory
        self.summary = summary
        self.notes: list[str] = []
        self._tables: dict[str, Table | Missing] = {}
        dimension = summary.get("dimension")
        if dimension not in (2, 3):
            dimension = self._guess_dimension()
        self.dim = dimension
        self.height = "z" if self.dim == 3 else "y"
        self.stress_unit = "mg/σ²" if self.dim == 3 else "mg/σ"

    def get(self, *keys, default=None):
        """summary[k1][k2]...; default where a key is missing or the value is null."""
        value = self.summary
        for key in keys:
            if not isinstance(value, dict) or value.get(key) is None:
                return default
            value = value[key]
        return value

    def note(self, message: str) -> None:
        self.notes.append(message)

    def table(self, relative: str, *required: str) -> Table:
        """The CSV file RUN_DIR/relative (read once), checked for the required columns."""
        if relative not in self._tables:
            try:
                self._tables[relative] = read_table(self.dir / relative, relative)
            except Missing as missing:
                self._tables[relative] = missing
        entry = self._tables[relative]
        if isinstance(entry, Missing):
            raise entry
        return entry.require(*required)

    def labelled_snapshots(self) -> dict[str, dict[str, str]]:
        """{label: snapshots.csv row} for fill, static, discharge (in that order; the last
        row carrying a label wins)."""
        table = self.table("snapshots.csv", "label", "particles")
        found = {}
        for i, label in enumerate(table.text("label")):
            if label in LABELS:
                found[label] = {c: table.text(c)[i] for c in table.columns}
        if not found:
            raise Missing("snapshots.csv has no fill, static or discharge snapshot")
        return {label: found[label] for label in LABELS if label in found}

    def snapshot(self, label: str) -> dict[str, str]:
        snapshot = self.labelled_snapshots().get(label)
        if snapshot is None:
            raise Missing(f"snapshots.csv has no '{label}' snapshot")
        return snapshot

    def particles(self, snapshot: dict[str, str]) -> Table:
        if not snapshot.get("particles"):
            raise Missing(f"snapshot {snapshot.get('index', '?')} names no particle file")
        velocity = ("vx", "vy", "vz") if self.dim == 3 else ("vx", "vy")
        return self.table(snapshot["particles"], "x", "y", self.height, *velocity, "diameter")

    def contacts(self, snapshot: dict[str, str]) -> Table:
        if not snapshot.get("contacts"):
            raise Missing(f"'{snapshot.get('label')}' snapshot has no contact file")
        displacement = ("dt_x", "dt_y", "dt_z") if self.dim == 3 else ("dt_x", "dt_y")
        return self.table(snapshot["contacts"], "kind", "x", "y", self.height, *displacement,
                          "dt_ratio")

    def _guess_dimension(self) -> int:
        try:
            first = self.table("snapshots.csv", "particles").text("particles")[0]
            dimension = 3 if self.table(first).has("z") else 2
        except Missing:
            dimension = 3
        print(f"note: summary.json gives no dimension; assuming {dimension}D")
        return dimension


# --------------------------------------------------------------------------- drawing helpers

def figure(panels: int, title: str, size=(4.8, 4.0), colour_bar: bool = False, **subplot_options):
    """A figure of `panels` axes in one row, each about size (inches), with a title, laid out
    automatically; colour_bar leaves room for one colour bar on the right."""
    width = size[0] * panels + (1.0 if colour_bar else 0.0)
    fig, axes = plt.subplots(1, panels, figsize=(width, size[1]), squeeze=False,
                             constrained_layout=True, **subplot_options)
    fig.suptitle(title)
    return fig, list(axes[0])


def hopper_outline(run: Run, top: float | None = None) -> list[np.ndarray]:
    """The left and right wall of the hopper in the (lateral, height) plane: from ±B/2 at
    height 0 to ±D/2 at the transition height, then vertical to the top. For a flat bottom
    (half-angle 90°) the transition height is 0 and the first segment is the base."""
    diameter, orifice = run.get("hopper", "diameter"), run.get("hopper", "orifice")
    if diameter is None or orifice is None:
        return []
    transition = run.get("hopper", "transition_height")
    if transition is None:
        angle = run.get("hopper", "half_angle", default=90.0)
        transition = 0.0 if angle >= 90 else (diameter - orifice) / 2 / math.tan(math.radians(angle))
    top = run.get("hopper", "height", default=top if top is not None else transition + diameter)
    right = np.array([[orifice / 2, 0.0], [diameter / 2, transition], [diameter / 2, top]])
    return [right * [-1, 1], right]


def vtp_array(xml: str, name: str, dtype: str) -> np.ndarray:
    """A DataArray of hopperdem's VTK XML (format="binary": base64 of a UInt64 byte count and
    the little-endian values)."""
    match = re.search(rf'<DataArray[^>]*Name="{name}"[^>]*>([^<]*)</DataArray>', xml)
    if not match:
        raise Missing(f"the VTK file has no {name} array")
    raw = base64.b64decode(match.group(1).strip())
    count = int.from_bytes(raw[:8], "little")
    return np.frombuffer(raw[8:8 + count], dtype=dtype)


class FieldMap:
    """A fields_WINDOW.vti map: `lateral` (r, or x) and `height` of its pixel centres, and each
    array as rows × columns (× components)."""

    def __init__(self, path: Path):
        if not path.is_file():
            raise Missing(f"{path.name} not found (fields.enabled = false, or the window was not reached)")
        xml = path.read_text()
        image = re.search(r'<ImageData WholeExtent="([^"]+)" Origin="([^"]+)" Spacing="([^"]+)"', xml)
        if not image:
            raise Missing(f"{path.name} is not VTK image data")
        extent = [int(v) for v in image.group(1).split()]
        origin = [float(v) for v in image.group(2).split()]
        spacing = [float(v) for v in image.group(3).split()]
        self.plane = extent[5] == 0  # a 2D run's x–y map; else x–z (r–z) with one y
        self.columns = extent[1] + 1
        self.rows = (extent[3] if self.plane else extent[5]) + 1
        self.lateral = origin[0] + spacing[0] * np.arange(self.columns)
        self.height = origin[1 if self.plane else 2] + spacing[0] * np.arange(self.rows)
        self.spacing = spacing[0]
        self._xml = xml

    def __getitem__(self, name: str) -> np.ndarray:
        values = vtp_array(self._xml, name, "<f8")
        components = values.size // (self.rows * self.columns)
        shape = (self.rows, self.columns) if components == 1 else (self.rows, self.columns, components)
        return values.reshape(shape)

    def vertical_velocity(self) -> tuple[np.ndarray, np.ndarray]:
        """(lateral, vertical) velocity components of the map's plane."""
        velocity = self["velocity"]
        return velocity[..., 0], velocity[..., 1 if self.plane else 2]


def full_section(run: Run, lateral: np.ndarray, *fields: np.ndarray, odd: tuple[int, ...] = ()):
    """An r–z map mirrored to −r, so that it shows the whole section as the particle pictures
    do (the fields at positions `odd`, radial components, change sign); other maps unchanged."""
    if run.get("fields", "grid") != "axisymmetric":
        return (lateral, *fields)
    mirrored = [np.concatenate([(-f if k in odd else f)[:, ::-1], f], axis=1) for k, f in enumerate(fields)]
    return (np.concatenate([-lateral[::-1], lateral]), *mirrored)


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


def draw_hopper(ax, run: Run, top: float | None = None) -> None:
    """The walls in the (lateral, height) plane: a mesh container's cut by y = 0 (its gate
    dotted), else the analytic hopper's outline."""
    section = mesh_section(run)
    if section:
        gate = run.get("container", "gate")
        for ends, index in section:
            ax.plot(ends[:, 0], ends[:, 1], color="0.6" if index == gate else "k",
                    linestyle=":" if index == gate else "-", linewidth=1.5)
        return
    for wall in hopper_outline(run, top):
        ax.plot(wall[:, 0], wall[:, 1], color="k", linewidth=1.5)


def draw_transition(ax, run: Run, horizontal: bool = True) -> None:
    """Mark the transition height (top of the converging section) as a dotted line."""
    transition = run.get("hopper", "transition_height")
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
    walls = [ends for ends, _ in mesh_section(run)] or hopper_outline(
        run, float(np.max(height + radius)) if len(height) else None)
    for wall in walls:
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


def slice_profiles(run: Run, labels, *columns: str) -> dict[str, Table]:
    """{label: slices.csv rows of the last snapshot carrying that label, by mid-height}."""
    table = run.table("slices.csv", "index", "label", "height_low", "height_high", *columns)
    profiles = {}
    for label in labels:
        rows = table.select(table.text("label") == label)
        if not len(rows):
            continue
        rows = rows.select(rows.num("index") == np.nanmax(rows.num("index")))
        profiles[label] = rows.select(np.argsort(mid_height(rows)))
    if not profiles:
        raise Missing(f"slices.csv has no rows labelled {', '.join(labels)}")
    return profiles


def mid_height(rows: Table) -> np.ndarray:
    return (rows.num("height_low") + rows.num("height_high")) / 2


# --------------------------------------------------------------------------- figures

def discharged_mass(run: Run):
    """(time, cumulative discharged mass, per-particle masses or None) from discharge.csv,
    or from the discharged_mass column of timeseries.csv when discharge.csv is missing."""
    try:
        table = run.table("discharge.csv", "time", "mass")
        order = np.argsort(table.num("time"))
        time, mass = table.num("time")[order], table.num("mass")[order]
        return time, np.cumsum(mass), mass
    except Missing as missing:
        try:
            series = run.table("timeseries.csv", "time", "discharged_mass")
        except Missing:
            raise Missing(f"{missing}, and timeseries.csv has no discharged_mass")
        run.note(f"{missing}: using discharged_mass of timeseries.csv")
        return series.num("time"), series.num("discharged_mass"), None


def plot_discharge(run: Run):
    """Paper Fig. 6c-d: discharged mass fraction vs time (left) and the discharge rate W(t)
    in bins of one time unit (right), with the measured mean rate over its window and the
    Beverloo prediction times the Rose-Tanaka factor (theory.beverloo.rate, which the
    simulator writes with the factor already applied)."""
    time, cumulative, masses = discharged_mass(run)
    opened, stop = run.get("phases", "open"), run.get("phases", "stop")
    fig, (left, right) = figure(2, "Discharge (paper Fig. 6c–d)")

    inside = run.get("discharge", "mass_inside_at_open")
    if inside:
        left.set_ylabel("discharged mass fraction")
    else:
        run.note("summary.json has no discharge.mass_inside_at_open: plotting mass, not fraction")
        inside = 1.0
        left.set_ylabel("discharged mass [m]")
    start_time = opened if opened is not None else time[0]
    left.step(np.concatenate([[start_time], time]), np.concatenate([[0.0], cumulative]) / inside,
              where="post", color="tab:blue")
    for moment, name in ((opened, "outlet opened"), (stop, "stop")):
        if moment is not None:
            left.axvline(moment, color="0.5", linestyle=":", linewidth=1)
            left.annotate(f" {name}", (moment, 0.98), xycoords=("data", "axes fraction"),
                          va="top", fontsize="small", color="0.4", rotation=90)
    left.set_xlabel(TIME_AXIS)

    end = stop if stop is not None else (math.ceil(time[-1]) if masses is not None else time[-1])
    edges = start_time + np.arange(0.0, math.floor(end - start_time + 1e-9) + 1.0)
    if len(edges) >= 2:
        if masses is not None:
            per_bin, _ = np.histogram(time, bins=edges, weights=masses)
        else:
            per_bin = np.diff(np.interp(edges, time, cumulative))
        right.stairs(per_bin / np.diff(edges), edges, color="tab:blue", label="W(t), 1-unit bins")
    else:
        run.note("discharge lasts less than one time unit: no W(t)")

    mean = run.get("discharge", "mean_rate")
    window = (run.get("discharge", "window", "start"), run.get("discharge", "window", "end"))
    if mean is not None:
        if None not in window:
            right.axvspan(*window, color="tab:orange", alpha=0.15, label="averaging window")
            right.hlines(mean, *window, color="tab:orange", linewidth=2,
                         label=f"measured mean W = {mean:.3g}")
        else:
            right.axhline(mean, color="tab:orange", linewidth=2, label=f"measured mean W = {mean:.3g}")
    else:
        run.note("summary.json has no discharge.mean_rate")
    # summary.json's Beverloo rates already include the Rose-Tanaka factor (theory.beverloo.note)
    beverloo = run.get("theory", "beverloo", "rate")
    factor = run.get("theory", "rose_tanaka_factor")
    if beverloo is not None:
        name = "Beverloo" + (f" × Rose–Tanaka ({factor:.3g})" if factor is not None else "")
        right.axhline(beverloo, color="k", linestyle="--",
                      label=f"{name}, overlap-corrected density = {beverloo:.3g}")
        nominal = run.get("theory", "beverloo", "rate_nominal")
        if nominal is not None:
            right.axhline(nominal, color="0.4", linestyle=":", label=f"same, nominal density = {nominal:.3g}")
    else:
        run.note("summary.json has no theory.beverloo.rate")
    right.set_xlabel(TIME_AXIS)
    right.set_ylabel(RATE_AXIS)
    right.set_ylim(0, right.get_ylim()[1] * 1.45)   # headroom for the legend
    right.legend(fontsize="small", loc="upper right")
    return fig


def patch_style(patch: str) -> dict:
    kind, _, side = patch.partition("_")
    marker, colour = PATCH_KINDS.get(kind, ("D", None))
    style = dict(marker=marker, color=colour, markersize=5, linestyle="none")
    if side == "right":
        style["markerfacecolor"] = "none"
    return style


def plot_wall_stress(run: Run, window: str):
    """Paper Fig. 6a-b: normal (left) and tangential (right) wall stress vs height for one
    averaging window, one marker series per wall patch, with the active (A), passive (P) and
    hydrostatic (H) predictions of wall_stress.csv where given."""
    table = run.table("wall_stress.csv", "window", "patch", "height", "normal_stress",
                      "tangential_stress")
    rows = table.select(table.text("window") == window)
    if not len(rows):
        raise Missing(f"wall_stress.csv has no '{window}' rows")
    fig, (normal, tangential) = figure(2, f"Wall stress, {window} window (paper Fig. 6a–b)",
                                       sharey=True)
    present = list(dict.fromkeys(rows.text("patch")))
    patches = [p for p in PATCH_ORDER if p in present] + [p for p in present if p not in PATCH_ORDER]
    labelled = set()
    meshed = run.get("container", "kind") == "mesh"
    for patch in patches:
        p = rows.select(rows.text("patch") == patch)
        p = p.select(np.argsort(p.num("height")))
        height = p.num("height")
        if meshed:  # one point per triangle, faint, and the area-weighted mean of 2σ height bands
            faint = dict(marker=".", markersize=3, linestyle="none", alpha=0.3)
            line, = normal.plot(p.num("normal_stress"), height, **faint)
            tangential.plot(p.num("tangential_stress"), height, color=line.get_color(), **faint)
            area, band = p.num("area"), np.floor(height / 2.0)
            bands = np.unique(band)
            mid = [float(np.mean(height[band == b])) for b in bands]
            for ax, column in ((normal, "normal_stress"), (tangential, "tangential_stress")):
                mean = [np.sum((p.num(column) * area)[band == b]) / np.sum(area[band == b]) for b in bands]
                ax.plot(mean, mid, color=line.get_color(), marker="o", markersize=3,
                        label=f"{patch} (2σ bands)" if ax is normal else None)
            continue
        normal.plot(p.num("normal_stress"), height, label=patch, **patch_style(patch))
        tangential.plot(p.num("tangential_stress"), height, label=patch, **patch_style(patch))
        for column, linestyle, name in THEORIES:
            if not p.has(column) or not np.isfinite(p.num(column)).any():
                continue
            given = np.isfinite(p.num(column))
            flat = np.ptp(height[given]) < 1e-9   # e.g. a base patch: all at one height
            normal.plot(p.num(column)[given], height[given], color="k",
                        linestyle="none" if flat else linestyle, marker="_" if flat else None,
                        markersize=12, linewidth=1,
                        label=None if name in labelled else name)
            labelled.add(name)
    for ax in (normal, tangential):
        draw_transition(ax, run)
    tangential.axvline(0.0, color="0.7", linewidth=0.8)
    normal.set_xlabel(f"normal wall stress [{run.stress_unit}]")
    tangential.set_xlabel(f"tangential wall stress [{run.stress_unit}]\n(> 0: material pulls wall down)")
    normal.set_ylabel(HEIGHT_AXIS)
    handles, names = normal.get_legend_handles_labels()
    order = sorted(range(len(names)), key=lambda i: names[i].split(" ")[0] not in patches)  # patches first
    normal.legend([handles[i] for i in order], [names[i] for i in order], fontsize="small")
    return fig


def plot_cross_sections(run: Run):
    """Paper Fig. 4: the fill, static and discharge snapshots as cross-sections, discs
    coloured by speed, inside the hopper outline (3D: the slice |y| < r in the x-z plane)."""
    panels = []
    for label, snapshot in run.labelled_snapshots().items():
        try:
            panels.append((label, snapshot, section_discs(run, run.particles(snapshot))))
        except Missing as missing:
            run.note(f"{label} snapshot skipped: {missing}")
    if not panels:
        raise Missing("no labelled snapshot has a readable particle file")
    speeds = np.concatenate([discs[3] for _, _, discs in panels])
    norm = Normalize(0.0, max(float(np.nanmax(speeds)) if len(speeds) else 0.0, 1e-12))
    box = view_box(run, *(np.concatenate([d[i] for _, _, d in panels]) for i in range(3)))
    title = "Cross-sections (paper Fig. 4)" + ("" if run.dim == 2 else ": spheres cut by y = 0")
    fig, axes = figure(len(panels), title, size=panel_size(box), colour_bar=True, sharey=True)
    for ax, (label, snapshot, discs) in zip(axes, panels):
        draw_discs(ax, *discs, cmap="viridis", norm=norm, edgecolor="k", linewidth=0.2)
        draw_hopper(ax, run, box[3])
        frame(ax, run, box)
        ax.set_title(f"{label}, t = {_to_float(snapshot.get('time', '')):.4g}\n"
                     f"{len(discs[0])} {'discs' if run.dim == 2 else 'spheres cut'}",
                     fontsize="medium")
    fig.colorbar(ScalarMappable(norm=norm, cmap="viridis"), ax=axes, label=SPEED_AXIS, shrink=0.8)
    return fig


def plot_displacement_vectors(run: Run):
    """Paper Fig. 10a: the tangential displacement δ_t of the static snapshot's contacts as
    arrows at the contact points (3D: contacts with |y| < 0.5), coloured by δ_t/δ_max,
    scaled so that the longest arrow is about 1σ."""
    snapshot = run.snapshot("static")
    contacts = run.contacts(snapshot)
    if run.dim == 3:
        contacts = contacts.select(np.abs(contacts.num("y")) < 0.5)
        if not len(contacts):
            raise Missing("no contact of the static snapshot lies within |y| < 0.5")
    dx, dh = contacts.num("dt_x"), contacts.num(f"dt_{run.height}")
    longest = float(np.nanmax(np.hypot(dx, dh)))
    try:
        discs = section_discs(run, run.particles(snapshot))
    except Missing as missing:
        run.note(f"no particles drawn: {missing}")
        discs = (contacts.num("x"), contacts.num(run.height), np.full(len(contacts), 0.5), None)
    box = view_box(run, np.concatenate([discs[0], contacts.num("x")]),
                   np.concatenate([discs[1], contacts.num(run.height)]),
                   np.concatenate([discs[2], np.zeros(len(contacts))]), bed_only=True)
    fig, (ax,) = figure(1, "Tangential displacement vectors,\nstatic snapshot (paper Fig. 10a)",
                        size=panel_size(box, width=5.0), colour_bar=True)
    if discs[3] is not None:
        draw_discs(ax, *discs[:3], facecolor="none", edgecolor="0.75", linewidth=0.4)
    arrows = ax.quiver(contacts.num("x"), contacts.num(run.height), dx, dh,
                       contacts.num("dt_ratio"), cmap="plasma", norm=Normalize(0.0, 1.0),
                       angles="xy", scale_units="xy", scale=longest if longest > 0 else 1.0,
                       width=0.0035, headwidth=3.5, headlength=4, headaxislength=3.5)
    draw_hopper(ax, run, box[3])
    region = run.get("measurement", "contact_region", default={})
    if None not in (region.get("lateral_max"), region.get("height_min"), region.get("height_max")):
        ax.add_patch(Rectangle((-region["lateral_max"], region["height_min"]),
                               2 * region["lateral_max"], region["height_max"] - region["height_min"],
                               fill=False, edgecolor="tab:red", linestyle="--",
                               label="contact region (Fig. 15)"))
        ax.legend(fontsize="small", loc="upper right")
    frame(ax, run, box)
    ax.set_title(f"t = {_to_float(snapshot.get('time', '')):.4g}, {len(contacts)} contacts, "
                 f"longest δ_t = {longest:.3g} σ drawn as 1 σ", fontsize="medium")
    fig.colorbar(arrows, ax=ax, label="δ_t/δ_max", shrink=0.8)
    return fig


def plot_slice_load(run: Run):
    """Paper Fig. 11: mean and largest normal contact force in horizontal slices vs the
    slice's mid-height, for the static and discharge snapshots."""
    return plot_profiles(run, ("static", "discharge"), "Normal contact force per slice (paper Fig. 11)",
                         [("mean_normal_load", f"mean normal contact force [{FORCE_UNIT}]"),
                          ("max_normal_load", f"largest normal contact force [{FORCE_UNIT}]")])


def plot_solid_fraction(run: Run):
    """Solid fraction of horizontal slices vs mid-height for the labelled snapshots."""
    return plot_profiles(run, LABELS, "Solid fraction per slice",
                         [("solid_fraction", "solid fraction")])


def plot_profiles(run: Run, labels, title: str, panels: list[tuple[str, str]]):
    """One panel per (slices.csv column, axis label) vs slice mid-height, one line per label."""
    profiles = slice_profiles(run, labels, *(column for column, _ in panels))
    fig, axes = figure(len(panels), title, sharex=True)
    for ax, (column, axis_label) in zip(axes, panels):
        for label, rows in profiles.items():
            time = rows.num("time")[0] if rows.has("time") else math.nan
            ax.plot(mid_height(rows), rows.num(column), marker="o", markersize=3,
                    color=LABEL_COLOURS[label], label=f"{label} (t = {time:.4g})")
        draw_transition(ax, run, horizontal=False)
        ax.set_xlabel("slice mid-height [σ]")
        ax.set_ylabel(axis_label)
        ax.legend(fontsize="small")
    return fig


def plot_dt_histogram(run: Run):
    """Paper Fig. 15: histogram of δ_t/δ_max (bins of 0.05) of the pair contacts inside the
    measurement region, static and discharge snapshots side by side."""
    region = run.get("measurement", "contact_region", default={})
    if None in (region.get("lateral_max"), region.get("height_min"), region.get("height_max")):
        run.note("summary.json has no complete measurement.contact_region: using all pair contacts")
    panels = []
    for label in ("static", "discharge"):
        try:
            contacts = run.contacts(run.snapshot(label))
        except Missing as missing:
            run.note(f"{label} panel skipped: {missing}")
            continue
        pairs = contacts.select(contacts.text("kind") == "pair")
        lateral = np.abs(pairs.num("x")) if run.dim == 2 else np.hypot(pairs.num("x"), pairs.num("y"))
        height = pairs.num(run.height)
        inside = np.ones(len(pairs), dtype=bool)
        if region.get("lateral_max") is not None:
            inside &= lateral <= region["lateral_max"]
        if region.get("height_min") is not None:
            inside &= height >= region["height_min"]
        if region.get("height_max") is not None:
            inside &= height <= region["height_max"]
        panels.append((label, pairs.num("dt_ratio")[inside]))
    if not panels:
        raise Missing("neither a static nor a discharge snapshot has contacts")
    fig, axes = figure(len(panels), "Mobilised friction of pair contacts (paper Fig. 15)", sharey=True)
    for ax, (label, ratio) in zip(axes, panels):
        ax.hist(ratio[np.isfinite(ratio)], bins=np.linspace(0.0, 1.0, 21),
                color=LABEL_COLOURS[label], edgecolor="k", linewidth=0.5)
        ax.set_title(f"{label}: {len(ratio)} pair contacts in region", fontsize="medium")
        ax.set_xlabel("δ_t/δ_max")
        ax.set_xlim(0, 1)
    axes[0].set_ylabel("number of contacts N_c")
    return fig


def fifo_index(insertion_order, discharge_time) -> float:
    """Spearman's rank correlation between the order particles came in (their ids: the inserter
    numbers them as it adds them) and the order they left: +1 first in, first out (mass flow
    drains the bed from the bottom, where the first came to rest), -1 last in, first out (the
    funnel of funnel flow takes the top first); NaN for fewer than two particles or no spread."""
    first = np.argsort(np.argsort(np.asarray(insertion_order, dtype=float), kind="stable"))
    second = np.argsort(np.argsort(np.asarray(discharge_time, dtype=float), kind="stable"))
    if len(first) < 2 or np.ptp(first) == 0 or np.ptp(second) == 0:
        return float("nan")
    return float(np.corrcoef(first, second)[0, 1])


def residence(run: Run):
    """The static bed at t_open (its particles, Table) and each one's residence time from
    t_open to its discharge (NaN: still inside at the end)."""
    bed = run.particles(run.snapshot("static"))
    if not bed.has("id"):
        raise Missing("the static snapshot has no id column")
    out = run.table("discharge.csv", "id", "time")
    opened = run.get("phases", "open", default=0.0)
    left = dict(zip(out.num("id").astype(np.int64), out.num("time")))
    times = np.array([left.get(int(i), np.nan) - opened for i in bed.num("id")])
    return bed, times


def plot_residence(run: Run):
    """Residence time to discharge: its distribution E(t) from t_open (the discharged part of
    the static bed) and from each particle's insertion, with the means, spreads and the
    first-in-first-out index, and the static bed's cross-section coloured by when each
    particle left (grey: still inside at the end)."""
    bed, times = residence(run)
    gone = np.isfinite(times)
    if not gone.any():
        raise Missing("no particle of the static bed was discharged")
    fifo = fifo_index(bed.num("id")[gone], times[gone])
    fig, (spread, section) = figure(2, "Residence time", size=(5.2, 4.6), colour_bar=True)
    bins = min(40, max(5, int(np.sqrt(gone.sum()))))
    spread.hist(times[gone], bins=bins, density=True, color="tab:blue", alpha=0.8, label="from t_open")
    mean, sd = float(np.mean(times[gone])), float(np.std(times[gone]))
    spread.axvline(mean, color="tab:blue", linestyle="--", label=f"mean {mean:.3g}, sd {sd:.3g}")
    out = run.table("discharge.csv", "time")
    if out.has("inserted"):  # from each particle's insertion (the filling's history included)
        stay = out.num("time") - out.num("inserted")
        spread.hist(stay, bins=bins, density=True, histtype="step", color="tab:orange", linewidth=1.5,
                    label="from insertion")
        spread.axvline(float(np.mean(stay)), color="tab:orange", linestyle="--",
                       label=f"mean {np.mean(stay):.3g}, sd {np.std(stay):.3g}")
    spread.set_xlabel("residence time [√(σ/g)]")
    spread.set_ylabel("E(t)")
    spread.set_title(f"{gone.sum()} of {len(times)} discharged; FIFO index {fifo:+.2f}", fontsize="medium")
    spread.legend(fontsize="small")
    discs = section_discs(run, bed)
    keep = np.abs(bed.num("y")) < bed.num("diameter") / 2 if run.dim == 3 else np.ones(len(bed), bool)
    shown = times[keep]
    norm = Normalize(0.0, float(np.nanmax(times[gone])))
    done = np.isfinite(shown)
    draw_discs(section, *(d[~done] for d in discs[:3]), facecolor="0.85", edgecolor="0.6", linewidth=0.2)
    draw_discs(section, *(d[done] for d in discs[:3]), shown[done], cmap="viridis_r", norm=norm,
               edgecolor="k", linewidth=0.2)
    box = view_box(run, *discs[:3], bed_only=True)
    draw_hopper(section, run, box[3])
    frame(section, run, box)
    section.set_title("the static bed, by when it left", fontsize="medium")
    fig.colorbar(ScalarMappable(norm=norm, cmap="viridis_r"), ax=section, label="residence time", shrink=0.8)
    return fig


def plot_layers(run: Run):
    """The static bed in coloured horizontal layers, as experimenters fill a hopper, and the
    same particles (by id) in the discharge snapshot and at the end: how the layers deform."""
    bed = run.particles(run.snapshot("static"))
    if not bed.has("id"):
        raise Missing("the static snapshot has no id column")
    heights = bed.num(run.height)
    edges = np.linspace(np.min(heights), np.max(heights) + 1e-9, 9)
    layer = dict(zip(bed.num("id").astype(np.int64), np.digitize(heights, edges) % 2))
    # The static snapshot, then three of the discharge's, evenly spread to its last.
    rows = run.table("snapshots.csv", "time", "phase", "particles")
    later = [k for k in range(len(rows)) if rows.text("phase")[k] in ("discharge", "done") and rows.text("particles")[k]]
    picked = [later[round(f * (len(later) - 1))] for f in (1 / 3, 2 / 3, 1)] if later else []
    snapshots = [run.snapshot("static")] + [{"time": rows.text("time")[k], "particles": rows.text("particles")[k]}
                                              for k in dict.fromkeys(picked)]
    panels = []
    for snapshot in snapshots:
        particles = run.particles(snapshot)
        discs = section_discs(run, particles)
        keep = np.abs(particles.num("y")) < particles.num("diameter") / 2 if run.dim == 3 else np.ones(len(particles), bool)
        ids = particles.num("id")[keep].astype(np.int64) if particles.has("id") else np.array([], np.int64)
        colour = [["tab:orange", "tab:blue"][layer[i]] if i in layer else "0.85" for i in ids]
        panels.append((snapshot, discs, colour))
    box = view_box(run, *(np.concatenate([d[i] for _, d, _ in panels]) for i in range(3)), bed_only=True)
    fig, axes = figure(len(panels), "Coloured layers of the static bed", size=panel_size(box), sharey=True)
    for ax, (snapshot, discs, colour) in zip(axes, panels):
        if len(colour) == len(discs[0]):
            draw_discs(ax, *discs[:3], facecolor=colour, edgecolor="k", linewidth=0.2)
        draw_hopper(ax, run, box[3])
        frame(ax, run, box)
        ax.set_title(f"t = {_to_float(snapshot.get('time', '')):.4g}\n{len(discs[0])} "
                     f"{'discs' if run.dim == 2 else 'spheres cut'}", fontsize="medium")
    return fig


def bed_rows(solid: np.ndarray, height: np.ndarray) -> float:
    """The height just above the highest row with bed in it (solid fraction above 0.05)."""
    filled = np.nonzero(np.nanmax(solid, axis=1) > 0.05)[0]
    return float(height[filled[-1]] + 1.0) if filled.size else float(height[-1])


def plot_fields(run: Run, window: str):
    """A window's coarse-grained fields (fields_WINDOW.vti): speed with streamlines of the mean
    velocity, solid fraction, pressure and shear stress (compression positive), and for a mixture
    the fines' share of the mass over their share of the mixture."""
    field = FieldMap(run.dir / f"fields_{window}.vti")
    vx, vz = field.vertical_velocity()
    try:  # a mixture's: the fines' share of the mass
        fines = field["fines_fraction"]
    except Missing:
        fines = None
    lateral, speed, solid, pressure, shear, vx, vz, *rest = full_section(
        run, field.lateral, field["speed"], field["solid_fraction"], field["pressure"], field["shear_stress"], vx, vz,
        *([fines] if fines is not None else []), odd=(4,))
    top = bed_rows(solid, field.height)
    rows = field.height <= top
    height = field.height[rows]
    extent = (lateral[0] - field.spacing / 2, lateral[-1] + field.spacing / 2,
              height[0] - field.spacing / 2, height[-1] + field.spacing / 2)
    width = extent[1] - extent[0]
    # Tall enough for the images at their aspect, with the titles, the axis and the colour bar
    # below (2.2 in): else the layout has no room and the figure's title runs over the panels'.
    panel = max(2.6, 1.2 + 2.4 * width / max(top, 1.0))
    tall = min(9.0, max(4.8, 2.2 + (panel - 0.4) * max(top, 1.0) / max(width, 1e-9)))
    fig, axes = figure(4 + len(rest), f"Coarse-grained fields, {window} window "
                          f"(w = {run.get('fields', 'width', default=0.5)}σ, "
                          f"{run.get('fields', 'samples', window, default='?')} snapshots)",
                       size=(panel, tall), sharey=True)
    bed = solid[rows] > 0.1
    shown = [("speed", np.where(bed, speed[rows], np.nan), SPEED_AXIS, "viridis"),
             ("solid fraction", solid[rows], "ν", "cividis"),
             ("pressure", np.where(bed, pressure[rows], np.nan), f"p [{run.stress_unit}]", "magma"),
             ("shear stress", np.where(bed, shear[rows], np.nan), f"τ = √J₂ [{run.stress_unit}]", "magma")]
    if rest:  # over the fines' share of the mixture, centred on 1
        share = run.get("segregation", "discharge", "fines_mass_fraction", default=None) or 1.0
        shown.append(("fines' share", np.where(bed, rest[0][rows] / share, np.nan), "share / the mixture's", "coolwarm"))
    for ax, (title, values, unit, cmap) in zip(axes, shown):
        finite = values[np.isfinite(values)]
        if title == "fines' share" and finite.size:
            spread = max(np.percentile(np.abs(finite - 1.0), 95), 0.05)  # the thin top rows are noise
            norm = Normalize(1.0 - spread, 1.0 + spread)
        elif title == "speed" and finite.size and finite.max() > 0:
            from matplotlib.colors import LogNorm
            norm = LogNorm(max(finite.max() * 1e-3, finite[finite > 0].min() if (finite > 0).any() else 1e-6),
                           finite.max())
        else:
            norm = Normalize(*(np.percentile(finite, [0, 100]) if finite.size else (0, 1)))
        image = ax.imshow(values, origin="lower", extent=extent, cmap=cmap, norm=norm, interpolation="nearest",
                          aspect="equal")
        if title == "speed" and np.isfinite(vx[rows]).any():
            ax.streamplot(lateral, height, np.nan_to_num(vx[rows]), np.nan_to_num(vz[rows]), color="w",
                          linewidth=0.5, density=1.2, arrowsize=0.6)
        draw_hopper(ax, run, top)
        ax.set_xlim(extent[0], extent[1])
        ax.set_ylim(min(0.0, extent[2]), top)
        ax.set_title(title, fontsize="medium")
        ax.set_xlabel(("r" if run.get("fields", "grid") == "axisymmetric" else "x") + " [σ]")
        fig.colorbar(image, ax=ax, label=unit, shrink=0.7, location="bottom")
    axes[0].set_ylabel(HEIGHT_AXIS)
    return fig


def plot_flow_pattern(run: Run):
    """The flow pattern of the dynamic window: the mean speed over the outlet's, with the
    stagnant zone outlined and the verdict; and Jenike's mass-flow boundary for cones
    (PHYSICS §5) at the run's δ, with the run's (φ_w, α)."""
    pattern = run.get("flow_pattern")
    if pattern is None:
        raise Missing("summary.json has no flow_pattern (fields off, or no discharging window)")
    field = FieldMap(run.dir / "fields_dynamic.vti")
    lateral, speed, solid = full_section(run, field.lateral, field["speed"], field["solid_fraction"])
    top = bed_rows(solid, field.height)
    rows = field.height <= top
    bulk = run.get("measurement", "bulk_solid_fraction", default=0.0)
    bed = solid[rows] >= 0.5 * bulk
    relative = np.where(bed, speed[rows] / max(pattern["outlet_speed"], 1e-12), np.nan)
    extent = (lateral[0] - field.spacing / 2, lateral[-1] + field.spacing / 2,
              field.height[rows][0] - field.spacing / 2, field.height[rows][-1] + field.spacing / 2)
    fig, (ax, jenike) = figure(2, f"Flow pattern: {pattern['verdict']}", size=(4.6, 4.6))
    from matplotlib.colors import LogNorm
    image = ax.imshow(relative, origin="lower", extent=extent, cmap="viridis", interpolation="nearest",
                      norm=LogNorm(1e-3, 1.0), aspect="equal")
    threshold = pattern["stagnant_speed_fraction"]
    if np.nanmin(relative) < threshold < np.nanmax(relative):
        ax.contour(lateral, field.height[rows], np.nan_to_num(relative, nan=1.0), levels=[threshold],
                   colors="w", linewidths=1.2)
    orifice = run.get("hopper", "orifice", default=0.0) / 2
    measured = pattern.get("boundary_angle")  # Rose & Tanaka's β is drawn beside a dead zone's angle
    for angle, style, colour, label in ((measured, "-", "tab:red", "dead zone"),
                                        (pattern.get("rose_tanaka_beta") if measured else None, "--", "tab:orange",
                                         "Rose & Tanaka β")):
        if angle:
            run_out = (top / math.tan(math.radians(angle)))
            for side in (-1, 1):
                ax.plot([side * orifice, side * (orifice + run_out)], [0, top], color=colour, linestyle=style,
                        linewidth=1.2, label=f"{label} {angle:.0f}°" if side > 0 else None)
    draw_hopper(ax, run, top)
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(min(0.0, extent[2]), top)
    ax.set_xlabel("lateral [σ]")
    ax.set_ylabel(HEIGHT_AXIS)
    ax.legend(fontsize="x-small", loc="upper right")
    ax.set_title(f"|v| / outlet's ({pattern['outlet_speed']:.2f}); white: {threshold:g}, "
                 f"stagnant {100 * pattern['stagnant_fraction']:.1f} %", fontsize="small")
    fig.colorbar(image, ax=ax, label="|v| / |v_outlet|", shrink=0.7)
    delta = pattern.get("internal_friction_angle") or 0.0
    wall = pattern.get("wall_friction_angle", 0.0)
    alpha = run.get("hopper", "half_angle", default=90.0)
    if delta > 0:
        phi = np.linspace(0.0, delta, 100)
        sin_delta = math.sin(math.radians(delta))
        beta = 0.5 * (phi + np.degrees(np.arcsin(np.minimum(1.0, np.sin(np.radians(phi)) / sin_delta))))
        critical = 90.0 - 0.5 * math.degrees(math.acos(min(1.0, (1 - sin_delta) / (2 * sin_delta)))) - beta
        jenike.fill_between(phi, 0, critical, color="tab:blue", alpha=0.15, label="mass flow (cone)")
        jenike.plot(phi, critical, color="tab:blue", label=f"Jenike's boundary, δ = {delta:.1f}°")
        if run.dim == 2:
            jenike.fill_between(phi, critical + 8, critical + 12, color="tab:green", alpha=0.2,
                                label="plane flow: 8–12° more (rule of thumb)")
    jenike.plot([wall], [alpha], "o", color="tab:red", label=f"this run: φ_w = {wall:.1f}°, α = {alpha:g}°")
    verdict = run.get("flow_pattern", "jenike", "verdict")
    jenike.set_title(f"Jenike: {verdict}" if verdict else "Jenike's closed form is for cones", fontsize="medium")
    jenike.set_xlabel("wall friction angle φ_w [°]")
    jenike.set_ylabel("hopper half-angle α [°]")
    jenike.set_ylim(0, 100)
    jenike.set_xlim(0, max(delta, wall) + 5)
    jenike.legend(fontsize="x-small", loc="lower left")
    source = pattern.get("internal_friction_angle_source", "")
    jenike.text(0.02, 0.97, f"δ {source}; mass-flow index "
                + ", ".join(f"{m['index']:.2f}" for m in pattern.get("mass_flow_index", [])),
                transform=jenike.transAxes, fontsize="x-small", va="top")
    return fig


def plot_segregation(run: Run):
    """A mixture's segregation (summary.json "segregation"): the fines' share of each tenth of
    the discharge over their share of the mixture, against the mass discharged, with the index;
    and the static bed's cross-section with the fines dark, its composition by place beside."""
    block = run.get("segregation")
    if block is None or "discharge" not in block:
        raise Missing("summary.json has no segregation block (not a mixture: particles.distribution = \"discrete\")")
    discharge = block["discharge"]
    fig, (curve, section) = figure(2, "Size segregation", size=(5.0, 4.6))
    points = discharge.get("curve", [])
    if points:
        x = [p["discharged_fraction"] for p in points]
        y = [p["fines_ratio"] for p in points]
        curve.plot(x, y, "o-", color="tab:blue", label=f"index {discharge.get('index', float('nan')):.3f} "
                   f"(random order: {discharge.get('index_of_random_order', float('nan')):.3f})")
    curve.axhline(1.0, color="0.5", linestyle=":", label="the mixture's composition")
    curve.set_xlabel("mass discharged / mass inserted")
    curve.set_ylabel("fines' share / their share of the mixture")
    curve.set_title(f"fines (d = {discharge['fines_diameter']:g}σ): {100 * discharge['fines_mass_fraction']:.0f} % "
                    "of the mass", fontsize="medium")
    curve.legend(fontsize="small")
    curve.grid(alpha=0.3)
    bed = run.particles(run.snapshot("static"))
    discs = section_discs(run, bed)
    fines = bed.num("diameter") <= discharge["fines_diameter"] + 1e-9
    keep = np.abs(bed.num("y")) < bed.num("diameter") / 2 if run.dim == 3 else np.ones(len(bed), bool)
    shown = fines[keep]
    draw_discs(section, *(d[~shown] for d in discs[:3]), facecolor="tab:orange", edgecolor="k", linewidth=0.2)
    draw_discs(section, *(d[shown] for d in discs[:3]), facecolor="tab:blue", edgecolor="k", linewidth=0.2)
    box = view_box(run, *discs[:3], bed_only=True)
    draw_hopper(section, run, box[3])
    frame(section, run, box)
    bed_block = block.get("static_bed", {})
    section.set_title("the bed at t_open: fines blue\n" + ", ".join(
        f"{name.replace('_', ' ')} {bed_block[name]:.2f}" for name in ("near_axis", "near_wall", "lower_half", "upper_half")
        if name in bed_block), fontsize="small")
    return fig


FIGURES = (
    ("discharge.png", plot_discharge),
    ("wall_stress_static.png", functools.partial(plot_wall_stress, window="static")),
    ("wall_stress_dynamic.png", functools.partial(plot_wall_stress, window="dynamic")),
    ("cross_sections.png", plot_cross_sections),
    ("displacement_vectors.png", plot_displacement_vectors),
    ("slice_load.png", plot_slice_load),
    ("dt_histogram.png", plot_dt_histogram),
    ("solid_fraction.png", plot_solid_fraction),
    ("residence_time.png", plot_residence),
    ("layers.png", plot_layers),
    ("fields_static.png", functools.partial(plot_fields, window="static")),
    ("fields_dynamic.png", functools.partial(plot_fields, window="dynamic")),
    ("flow_pattern.png", plot_flow_pattern),
    ("segregation.png", plot_segregation),
)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("run_dir", type=Path, metavar="RUN_DIR", help="a hopperdem output directory")
    parser.add_argument("--out", type=Path, metavar="DIR", help="where to write (default RUN_DIR/plots)")
    args = parser.parse_args(argv)
    if not args.run_dir.is_dir():
        print(f"error: run directory {args.run_dir} does not exist", file=sys.stderr)
        return 1
    summary_path = args.run_dir / "summary.json"
    try:
        summary = json.loads(summary_path.read_text())
    except FileNotFoundError:
        print(f"error: {summary_path} not found: is {args.run_dir} a hopperdem run directory?",
              file=sys.stderr)
        return 1
    except (OSError, ValueError) as error:
        print(f"error: cannot read {summary_path}: {error}", file=sys.stderr)
        return 1
    if not isinstance(summary, dict):
        print(f"error: {summary_path} does not hold a JSON object", file=sys.stderr)
        return 1
    out = args.out if args.out is not None else args.run_dir / "plots"
    out.mkdir(parents=True, exist_ok=True)
    run = Run(args.run_dir, summary)
    for name, plot in FIGURES:
        run.notes = []
        try:
            fig = plot(run)
        except Missing as missing:
            print(f"skipped {name}: {missing}")
        else:
            save_figure(fig, out / name, dpi=130)
            plt.close(fig)
            print(f"wrote {out / name}")
        for note in run.notes:
            print(f"  note: {note}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
