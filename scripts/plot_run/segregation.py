"""segregation.png: a mixture's segregation curve and its bed at t_open."""

from __future__ import annotations

import numpy as np

from .drawing import draw_discs, draw_hopper, figure, frame, section_discs, view_box
from .reader import Missing, Run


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
