"""A finished (or interrupted) run's folder as Python objects: hopperdem.read_run(folder).

    run = hopperdem.read_run("results/paper-2d-ff")
    run.summary["discharge"]["rate"]         # summary.json, a dict
    run.timeseries.plot(x="time", y="discharged_mass")   # pandas DataFrames
    run.snapshots.at(30.0)                   # the particles at the snapshot nearest t = 30, read then
    run.fields["static"]["solid_fraction"]   # numpy arrays on the grid of run.fields["static"].x, .y

Every table is read from its file when first asked for, once.
"""
import base64
import functools
import json
import pathlib
import xml.etree.ElementTree as ElementTree

import numpy as np
import pandas

__all__ = ["read_run", "Run", "Snapshots", "FieldGrid"]

# VTK's type names in hopperdem's XML files, as numpy's
_VTK_TYPES = {"Float64": "<f8", "Float32": "<f4", "Int64": "<i8", "UInt64": "<u8", "Int32": "<i4", "UInt32": "<u4",
              "UInt8": "u1", "Int8": "i1"}


def _data_array(element):
    """A <DataArray format="binary"> as a numpy array (base64 of a UInt64 byte count, then the bytes), one row per
    tuple when it has several components."""
    if element.get("format") != "binary":
        raise ValueError(f"DataArray '{element.get('Name')}' is not in hopperdem's binary format")
    raw = base64.b64decode("".join((element.text or "").split()))
    count = int(np.frombuffer(raw[:8], "<u8")[0])
    values = np.frombuffer(raw[8:8 + count], _VTK_TYPES[element.get("type")])
    components = int(element.get("NumberOfComponents", "1"))
    return values.reshape(-1, components) if components > 1 else values


class FieldGrid(dict):
    """One window's coarse-grained fields (fields_WINDOW.vti): name -> numpy array on the grid, indexed
    [z, y, x] (2D: [y, x]) with a last axis for vectors (3) and tensors (3x3); x, y (and z) are the cell centres."""

    def __init__(self, path):
        super().__init__()
        image = ElementTree.parse(path).getroot().find("ImageData")
        extent = [int(v) for v in image.get("WholeExtent").split()]
        origin = [float(v) for v in image.get("Origin").split()]
        spacing = [float(v) for v in image.get("Spacing").split()]
        counts = [extent[2 * k + 1] - extent[2 * k] + 1 for k in range(3)]
        self.origin, self.spacing, self.shape = tuple(origin), tuple(spacing), tuple(counts)
        self.x, self.y, self.z = (origin[k] + spacing[k] * np.arange(counts[k]) for k in range(3))
        grid = tuple(reversed([n for n in counts if n > 1] or [1]))
        for array in image.iter("DataArray"):
            values = _data_array(array)
            tail = () if values.ndim == 1 else ((3, 3) if values.shape[1] == 9 else (values.shape[1],))
            self[array.get("Name")] = values.reshape(grid + tail)
        self.path = pathlib.Path(path)

    def __repr__(self):
        return f"<hopperdem.FieldGrid {self.path.name}: {' x '.join(map(str, self.shape))}, {', '.join(self)}>"


def _snapshot_vtp(path, dimension):
    """The particles of a snapshot_NNNNN.vtp as a DataFrame, with the CSV snapshot's columns."""
    piece = ElementTree.parse(path).getroot().find("PolyData/Piece")
    arrays = {a.get("Name"): _data_array(a) for a in piece.iter("DataArray")}
    points = arrays["Points"]
    columns = {"id": arrays["id"]}
    for k, axis in enumerate("xyz"[:dimension]):
        columns[axis] = points[:, k]
    for k, axis in enumerate("xyz"[:dimension]):
        columns["v" + axis] = arrays["velocity"][:, k]
    spin = arrays["angular_velocity"]
    if dimension == 2:
        columns["omega"] = spin[:, 2]
    else:
        for k, axis in enumerate("xyz"):
            columns["w" + axis] = spin[:, k]
    columns["diameter"] = arrays["diameter"]
    columns["species"] = arrays["species"]
    return pandas.DataFrame(columns)


class Snapshots:
    """The run's snapshots (snapshots.csv), each read when asked for: len(), .times, [i] and .at(time)
    give the particles as a DataFrame; .contacts(i) the contact list where the run wrote one."""

    def __init__(self, folder, dimension):
        self._folder, self._dimension = folder, dimension
        index = folder / "snapshots.csv"
        self.index = pandas.read_csv(index) if index.exists() else pandas.DataFrame(
            columns=["index", "time", "phase", "label", "particles", "contacts"])
        self.times = self.index["time"].to_numpy(dtype=float)

    def __len__(self):
        return len(self.index)

    def _row(self, i):
        if not -len(self) <= i < len(self):
            raise IndexError(f"snapshot {i}: the run has {len(self)} (0 to {len(self) - 1})")
        return self.index.iloc[i]

    @functools.lru_cache(maxsize=8)
    def __getitem__(self, i):
        row = self._row(i)
        listed = row["particles"] if isinstance(row["particles"], str) else ""
        path = self._folder / listed if listed else self._folder / "snapshots" / f"snapshot_{int(row['index']):05}.vtp"
        if path.suffix == ".csv":
            return pandas.read_csv(path)
        vtp = path.with_suffix(".vtp")
        if not vtp.exists():
            raise FileNotFoundError(f"{self._folder}: snapshot {i} (t = {row['time']}) has no file: {vtp.name} is missing")
        return _snapshot_vtp(vtp, self._dimension)

    def at(self, time):
        """The particles at the snapshot nearest `time`."""
        if len(self) == 0:
            raise LookupError(f"{self._folder}: the run wrote no snapshots (output.snapshot_times or "
                              "output.snapshot_interval)")
        return self[int(np.argmin(np.abs(self.times - time)))]

    def contacts(self, i):
        """Snapshot i's contacts (contacts_NNNNN.csv, written beside a CSV snapshot with output.contact_csv)."""
        listed = self._row(i)["contacts"]
        if not isinstance(listed, str) or not listed:
            raise LookupError(f"{self._folder}: snapshot {i} has no contact list (output.snapshot_csv and "
                              "output.contact_csv write one)")
        return pandas.read_csv(self._folder / listed)

    def __iter__(self):
        return (self[i] for i in range(len(self)))

    def __repr__(self):
        span = f", t = {self.times[0]:g} to {self.times[-1]:g}" if len(self) else ""
        return f"<hopperdem.Snapshots {len(self)}{span}>"


class Run:
    """A run folder: summary (dict), settings (dict), timeseries, discharge, wall_stress, slices and clogs
    (pandas DataFrames; an empty one where the run wrote no such file), snapshots (Snapshots), fields
    (dict of window -> FieldGrid)."""

    def __init__(self, folder):
        self.folder = pathlib.Path(folder)
        if not self.folder.is_dir():
            raise FileNotFoundError(f"read_run: '{folder}' is not a folder")
        if not (self.folder / "run.json").exists():
            raise FileNotFoundError(f"read_run: '{folder}' holds no run.json: not a hopperdem run's folder")

    def _json(self, name):
        with open(self.folder / name, encoding="utf-8") as f:
            return json.load(f)

    def _table(self, name):
        path = self.folder / name
        return pandas.read_csv(path) if path.exists() else pandas.DataFrame()

    @functools.cached_property
    def summary(self):
        """summary.json (a run still going, or cut off, has none: FileNotFoundError says so)."""
        if not (self.folder / "summary.json").exists():
            raise FileNotFoundError(f"{self.folder}: no summary.json: the run has not finished (resume it with "
                                    f"`hopperdem resume {self.folder}`)")
        return self._json("summary.json")

    @functools.cached_property
    def run_record(self):
        """run.json: the command, version, start time and settings."""
        return self._json("run.json")

    @property
    def settings(self):
        return self.run_record["settings"]

    timeseries = functools.cached_property(lambda self: self._table("timeseries.csv"))
    discharge = functools.cached_property(lambda self: self._table("discharge.csv"))
    wall_stress = functools.cached_property(lambda self: self._table("wall_stress.csv"))
    slices = functools.cached_property(lambda self: self._table("slices.csv"))
    clogs = functools.cached_property(lambda self: self._table("clogs.csv"))

    @functools.cached_property
    def snapshots(self):
        return Snapshots(self.folder, self.settings["simulation"]["dimension"])

    @functools.cached_property
    def fields(self):
        return {path.stem[len("fields_"):]: FieldGrid(path) for path in sorted(self.folder.glob("fields_*.vti"))}

    def __repr__(self):
        return f"<hopperdem.Run {self.folder}>"


def read_run(folder):
    """The run in `folder` (what `hopperdem run --out folder` wrote), its files read when first asked for."""
    return Run(folder)
