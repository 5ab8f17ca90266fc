"""Reading a run folder: summary.json, run.json's resolved settings, the CSV tables and the
VTK files of the fields and the walls. A figure whose inputs are absent raises Missing."""

from __future__ import annotations

import base64
import csv
import json
import math
import re
from pathlib import Path

import numpy as np

LABELS = ("fill", "settle", "static", "discharge")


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
            self._numbers[column] = np.array([to_float(v) for v in self._raw[column]], dtype=float)
        return self._numbers[column]

    def select(self, mask: np.ndarray) -> "Table":
        return Table(self.name, {c: v[mask] for c, v in self._raw.items()})


def _lookup(tree: dict, keys, default):
    value = tree
    for key in keys:
        if not isinstance(value, dict) or value.get(key) is None:
            return default
        value = value[key]
    return value


def _run_record(path: Path, block: str) -> dict:
    """One block of run.json: "settings" (the scenario as resolved) or "container" (its
    measures); empty when the file or the block is absent or unreadable (a sparse folder still
    plots what summary.json allows)."""
    try:
        value = json.loads(path.read_text()).get(block)
    except (OSError, ValueError, AttributeError):
        return {}
    return value if isinstance(value, dict) else {}


def to_float(text: str) -> float:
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
    """One run directory: summary.json, run.json's resolved settings, cached CSV tables and the
    notes of the current figure."""

    def __init__(self, directory: Path, summary: dict):
        self.dir = directory
        self.summary = summary
        self.settings = _run_record(directory / "run.json", "settings")
        self.container = _run_record(directory / "run.json", "container")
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
        return _lookup(self.summary, keys, default)

    def setting(self, *keys, default=None):
        """run.json's settings[k1][k2]... (the scenario as resolved); default where missing."""
        return _lookup(self.settings, keys, default)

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

