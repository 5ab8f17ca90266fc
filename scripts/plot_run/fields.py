"""The coarse-grained fields (fields_WINDOW.vti): fields_static.png, fields_dynamic.png and
flow_pattern.png, the stagnant zone with Jenike's mass-flow boundary."""

from __future__ import annotations

import math

import numpy as np
from matplotlib.colors import LogNorm, Normalize

from . import geometry
from .drawing import HEIGHT_AXIS, SPEED_AXIS, draw_arch, draw_hopper, figure
from .reader import FieldMap, Missing, Run


def full_section(run: Run, lateral: np.ndarray, *fields: np.ndarray, odd: tuple[int, ...] = ()):
    """An r–z map mirrored to −r, so that it shows the whole section as the particle pictures
    do (the fields at positions `odd`, radial components, change sign); other maps unchanged."""
    if run.get("fields", "grid") != "axisymmetric":
        return (lateral, *fields)
    mirrored = [np.concatenate([(-f if k in odd else f)[:, ::-1], f], axis=1) for k, f in enumerate(fields)]
    return (np.concatenate([-lateral[::-1], lateral]), *mirrored)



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
    stagnant zone outlined and the verdict, and the arch's span and crown when an arch stopped
    the flow (labelled "cohesive arch" or "arch (clog)"); and Jenike's mass-flow boundary for cones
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
    image = ax.imshow(relative, origin="lower", extent=extent, cmap="viridis", interpolation="nearest",
                      norm=LogNorm(1e-3, 1.0), aspect="equal")
    threshold = pattern["stagnant_speed_fraction"]
    if np.nanmin(relative) < threshold < np.nanmax(relative):
        ax.contour(lateral, field.height[rows], np.nan_to_num(relative, nan=1.0), levels=[threshold],
                   colors="w", linewidths=1.2)
    measured = pattern.get("boundary_angle")  # Rose & Tanaka's β is drawn beside a dead zone's angle
    for angle, style, colour, label in ((measured, "-", "tab:red", "dead zone"),
                                        (pattern.get("rose_tanaka_beta") if measured else None, "--", "tab:orange",
                                         "Rose & Tanaka β")):
        if angle:
            left, right = geometry.boundary_from_orifice(run, angle, top)
            for line, name in ((left, None), (right, f"{label} {angle:.0f}°")):
                ax.plot(line[:, 0], line[:, 1], color=colour, linestyle=style, linewidth=1.2, label=name)
    # What the verdict counts: the stretches of wall along which the bed rests (both halves of
    # an axisymmetric map's section).
    mirrored = run.get("fields", "grid") == "axisymmetric"
    for k, stretch in enumerate(pattern.get("stagnant_wall", [])):
        (x0, z0), (x1, z1) = stretch["from"], stretch["to"]
        for sign in ((1, -1) if mirrored else (1,)):
            ax.plot([sign * x0, sign * x1], [z0, z1], color="tab:red", linewidth=4, alpha=0.8, solid_capstyle="butt",
                    label=(f"stagnant wall ({100 * pattern.get('stagnant_wall_fraction', 0):.0f} %)"
                           if k == 0 and sign == 1 else None))
    draw_hopper(ax, run, top)
    draw_arch(ax, run)  # the arch that stopped the flow, when one did
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(min(0.0, extent[2]), top)
    ax.set_xlabel("lateral [σ]")
    ax.set_ylabel(HEIGHT_AXIS)
    if ax.get_legend_handles_labels()[0]:  # nothing labelled in mass flow: no empty box
        ax.legend(fontsize="x-small", loc="upper right")
    ax.set_title(f"|v| / outlet's ({pattern['outlet_speed']:.2f}); white: {threshold:g}, "
                 f"stagnant {100 * pattern['stagnant_fraction']:.1f} %", fontsize="small")
    fig.colorbar(image, ax=ax, label="|v| / |v_outlet|", shrink=0.7)
    delta = pattern.get("internal_friction_angle") or 0.0
    wall = pattern.get("wall_friction_angle", 0.0)
    alpha = geometry.half_angle(run)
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
