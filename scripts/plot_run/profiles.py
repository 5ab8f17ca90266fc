"""The per-slice profiles of slices.csv against height: slice_load.png (paper Fig. 11) and
solid_fraction.png."""

from __future__ import annotations

import math

import numpy as np

from .drawing import FORCE_UNIT, LABEL_COLOURS, draw_transition, figure
from .reader import LABELS, Missing, Run, Table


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
