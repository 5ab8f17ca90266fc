"""wall_stress_static.png and wall_stress_dynamic.png (paper Fig. 6a-b): the wall stresses
against height, one series per wall patch, with the theories of wall_stress.csv."""

from __future__ import annotations

import numpy as np

from .drawing import HEIGHT_AXIS, draw_transition, figure
from .reader import Missing, Run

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
