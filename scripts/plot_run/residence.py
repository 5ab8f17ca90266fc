"""residence_time.png: how long the static bed's particles stayed, E(t), and the
first-in-first-out index."""

from __future__ import annotations

import numpy as np
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize

from .drawing import draw_discs, draw_hopper, figure, frame, section_discs, view_box
from .reader import Missing, Run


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
