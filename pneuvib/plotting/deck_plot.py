"""The deck profile at a glance: throw number and conveying velocity along the deck, with the local paths."""

from __future__ import annotations

from pathlib import Path
from typing import Union

import numpy as np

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
