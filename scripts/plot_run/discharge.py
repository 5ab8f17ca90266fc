"""discharge.png (paper Fig. 6c-d): the discharged mass and the discharge rate W(t)."""

from __future__ import annotations

import math

import numpy as np

from .drawing import RATE_AXIS, TIME_AXIS, figure
from .reader import Missing, Run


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
