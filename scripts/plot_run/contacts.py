"""The contact pictures: displacement_vectors.png (paper Fig. 10a), the tangential
displacements of the static bed, and dt_histogram.png (paper Fig. 15), the mobilised friction."""

from __future__ import annotations

import numpy as np
from matplotlib.colors import Normalize
from matplotlib.patches import Rectangle

from .drawing import LABEL_COLOURS, draw_discs, draw_hopper, figure, frame, panel_size, section_discs, view_box
from .reader import Missing, Run, to_float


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
    ax.set_title(f"t = {to_float(snapshot.get('time', '')):.4g}, {len(contacts)} contacts, "
                 f"longest δ_t = {longest:.3g} σ drawn as 1 σ", fontsize="medium")
    fig.colorbar(arrows, ax=ax, label="δ_t/δ_max", shrink=0.8)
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
