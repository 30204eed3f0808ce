"""The deck at a glance: a planar deck's profile (throw number and conveying velocity along it, with the
local paths), or a spatial deck's grid (the material's velocity in the deck's plane over the deck)."""

from __future__ import annotations

from pathlib import Path
from typing import Union

import numpy as np
from matplotlib.patches import Rectangle

from pneuvib.plotting.figure_file import new_figure, save_figure


def deck_figure(profile):
    """Three panels over the deck coordinate s [mm] (positive toward +x): each point's path in the
    deck frame drawn magnified at its position (equal scales in t and n), the throw number Γ, and
    the conveying velocity (the placements' share-weighted mean) with the splits and, at
    multistable points, each motion reached."""
    s = profile.positions * 1e3
    throw = np.array([p.throw_number for p in profile.points])
    figure = new_figure(figsize=(9, 8))
    paths, middle, bottom = figure.subplots(3, 1, sharex=True, height_ratios=[1.2, 1.0, 1.2])
    largest = max(max(p.ellipse.a for p in profile.points), 1e-12)
    spacing = (s[-1] - s[0]) / max(len(s) - 1, 1)
    scale = 0.45 * spacing / (largest * 1e3)  # the largest path spans 90 % of the points' spacing
    theta = np.linspace(0.0, 2.0 * np.pi, 60)
    for point in profile.points:
        h = point.harmonics
        t = h.tangential_amplitude * 1e3 * np.cos(theta + h.tangential_phase)
        n = h.normal_amplitude * 1e3 * np.cos(theta + h.normal_phase)
        paths.plot(point.position * 1e3 + scale * t, scale * n, color="0.2", lw=0.9)
    paths.axhline(0.0, color="0.6", lw=0.6)
    paths.set_aspect("equal", adjustable="datalim")
    paths.set_ylabel(f"n ×{scale:.0f} [mm]")
    paths.set_title(f"each deck point's path in the deck frame (t along, n normal), magnified ×{scale:.0f}", fontsize="small")
    middle.plot(s, throw, "o-", color="tab:blue", label="Γ = A_n ω² / (g cos α)")
    middle.axhline(1.0, color="0.4", lw=0.8, ls="--", label="Γ = 1: flight begins")
    middle.axhline(3.3, color="tab:red", lw=0.8, ls=":", label="Γ ≈ 3.3: flights outlast a period")
    middle.set_ylabel("throw number Γ [-]")
    middle.set_ylim(0.0, max(throw.max() * 1.15, 1.5))
    middle.grid(True, lw=0.3)
    middle.legend(fontsize="small", loc="upper center", ncol=3)
    v = profile.velocities * 1e3
    colours = ["tab:green" if x > 0 else "tab:red" if x < 0 else "0.5" for x in v]
    bottom.axhline(0.0, color="0.3", lw=0.8)
    bottom.plot(s, v, "-", color="0.5", lw=0.8)
    bottom.scatter(s, v, c=colours, zorder=3)
    multistable = profile.multistable
    if multistable.any():  # each motion reached at a multistable point, sized by its share
        for position, ensemble in zip(s[multistable], np.array(profile.conveying, dtype=object)[multistable]):
            motions = np.array([a.conveying_velocity * 1e3 for a in ensemble.attractors])
            shares = np.array([a.share for a in ensemble.attractors])
            bottom.scatter(
                np.full(len(motions), position), motions, s=20 + 160 * shares, facecolors="none", edgecolors="tab:purple", zorder=4
            )
        bottom.scatter([], [], s=60, facecolors="none", edgecolors="tab:purple", label="multistable: each motion, sized by its share")
        bottom.legend(fontsize="small", loc="best")
    for split in profile.splits:
        bottom.axvline(split.position * 1e3, color="tab:orange", lw=1.0, ls="--")
        bottom.annotate(f" {split.kind}", (split.position * 1e3, 0.0), color="tab:orange", fontsize="small")
    bottom.set_ylabel("conveying velocity [mm/s]\n(+: toward +x)")
    bottom.set_xlabel("deck coordinate s [mm] from the deck's centre, positive toward +x")
    bottom.grid(True, lw=0.3)
    figure.suptitle(
        f"Deck profile: mean conveying velocity {profile.mean_conveying_velocity * 1e3:.1f} mm/s"
        + ("" if profile.residence_time is None else f", residence {profile.residence_time:.1f} s")
    )
    return figure


def plot_deck_profile(profile, path: Union[str, Path]) -> Path:
    """Write :func:`deck_figure` to ``path`` atomically."""
    return save_figure(deck_figure(profile), path)


def surface_deck_figure(points, length: float, width: float):
    """A spatial machine's deck (:class:`~pneuvib.deck.surface_motion.SurfacePoint` each): a plan of the
    deck, (s, w) [mm], with each point's conveying velocity in the deck's plane as an arrow coloured
    by its throw number; and, along the deck for each row across it, the throw number and the
    velocity's two components (t₁ along the deck, t₂ across it)."""
    positions = np.array([p.position for p in points]) * 1e3
    velocity = np.array([p.conveying.conveying_velocity for p in points]) * 1e3
    throw = np.array([p.throw_number for p in points])
    figure = new_figure(figsize=(9, 9))
    plan, middle, bottom = figure.subplots(3, 1, height_ratios=[1.3, 1.0, 1.0])
    plan.add_patch(Rectangle((-length * 500.0, -width * 500.0), length * 1e3, width * 1e3, fill=False, color="0.5", lw=0.8))
    arrows = plan.quiver(positions[:, 0], positions[:, 1], velocity[:, 0], velocity[:, 1], throw, cmap="viridis", angles="xy")
    figure.colorbar(arrows, ax=plan, label="throw number Γ [-]")
    plan.set_aspect("equal", adjustable="datalim")
    plan.set_xlabel("s [mm] along the deck, toward +x")
    plan.set_ylabel("w [mm] across it, toward +y")
    plan.set_title("the material's conveying velocity in the deck's plane (arrows, to one scale)", fontsize="small")
    rows = sorted(set(np.round(positions[:, 1], 6)))
    for row in rows:
        on_row = np.isclose(positions[:, 1], row)
        order = np.argsort(positions[on_row, 0])
        s = positions[on_row, 0][order]
        middle.plot(s, throw[on_row][order], "o-", label=f"w = {row:+.0f} mm")
        line = bottom.plot(s, velocity[on_row, 0][order], "o-", label=f"t₁, w = {row:+.0f} mm")[0]
        bottom.plot(s, velocity[on_row, 1][order], "x--", color=line.get_color(), label=f"t₂, w = {row:+.0f} mm")
    middle.axhline(1.0, color="0.4", lw=0.8, ls="--")
    middle.set_ylabel("throw number Γ [-]")
    middle.grid(True, lw=0.3)
    middle.legend(fontsize="small", ncol=3)
    bottom.axhline(0.0, color="0.3", lw=0.8)
    bottom.set_ylabel("conveying velocity [mm/s]")
    bottom.set_xlabel("deck coordinate s [mm] from the deck's centre, positive toward +x")
    bottom.grid(True, lw=0.3)
    bottom.legend(fontsize="small", ncol=3)
    mean = velocity.mean(axis=0)
    figure.suptitle(f"Spatial deck: mean conveying velocity ({mean[0]:.1f}, {mean[1]:.1f}) mm/s along and across it")
    return figure


def plot_surface_deck(points, length: float, width: float, path: Union[str, Path]) -> Path:
    """Write :func:`surface_deck_figure` to ``path`` atomically."""
    return save_figure(surface_deck_figure(points, length, width), path)
