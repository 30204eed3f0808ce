"""A screened feed at a glance: the size distributions, the partition curve, and the bed along the deck."""

from __future__ import annotations

from pathlib import Path
from typing import Union

import numpy as np

from pneuvib.plotting.figure_file import new_figure, save_figure


def screening_figure(result, profile):
    """Three panels: the feed's, undersize's and oversize's cumulative passing against size; the
    partition curve (fraction to oversize per class) with d50; and the bed's depth and the conveying
    velocity along the deck, multistable points marked (``profile``: a planar deck's
    :class:`~pneuvib.deck.deck_profile.DeckProfile`, or a spatial one's
    :class:`~pneuvib.deck.surface_motion.DeckLine`)."""
    figure = new_figure(figsize=(12, 3.8))
    sizes_panel, partition, bed = figure.subplots(1, 3)
    classes = result.classes
    edges = np.r_[classes.lower[0], classes.upper] * 1e3
    for rates, label, style in ((result.feed, "feed", "k-"), (result.undersize, "undersize", "C0-"), (result.oversize, "oversize", "C3-")):
        if rates is None:
            continue
        total = rates.sum()
        sizes_panel.plot(edges, np.r_[0.0, np.cumsum(rates) / total] if total > 0 else np.zeros(len(edges)), style, label=label)
    sizes_panel.set_xlabel("size [mm]")
    sizes_panel.set_ylabel("cumulative passing [-]")
    sizes_panel.legend(fontsize="small")
    sizes_panel.grid(True, lw=0.3)
    if result.crosses:
        partition.plot(classes.sizes * 1e3, result.to_oversize, "o-", color="C2")
        if result.d50 is not None:
            partition.axvline(result.d50 * 1e3, color="0.4", ls="--", lw=0.8)
            partition.annotate(f" d50 {result.d50 * 1e3:.2f} mm", (result.d50 * 1e3, 0.5), fontsize="small")
        partition.set_title(f"efficiency {result.efficiency:.3f}, capacity {result.capacity:.3g} kg/s", fontsize="small")
        positions = np.array([b.position for b in result.bed]) * 1e3
        bed.plot(positions, [b.depth * 1e3 for b in result.bed], "s-", color="C1", label="bed depth [mm]")
        bed.set_ylabel("bed depth [mm]", color="C1")
        speed = bed.twinx()
        speed.plot(positions, [b.conveying_velocity * 1e3 for b in result.bed], "o-", ms=3, color="C0")
        speed.set_ylabel("conveying velocity [mm/s]", color="C0")
        multistable = profile.multistable
        if multistable.any():
            speed.plot(profile.positions[multistable] * 1e3, profile.velocities[multistable] * 1e3, "kx", label="multistable")
            speed.legend(fontsize="small")
    else:
        partition.text(0.5, 0.5, "no products:\nthe flow does not cross the deck", ha="center", va="center", transform=partition.transAxes)
        bed.plot(profile.positions * 1e3, profile.velocities * 1e3, "o-", ms=3, color="C0")
        bed.axhline(0.0, color="0.6", lw=0.6)
        bed.set_ylabel("conveying velocity [mm/s]")
    partition.set_xlabel("size [mm]")
    partition.set_ylabel("fraction to oversize [-]")
    partition.set_ylim(-0.05, 1.05)
    partition.grid(True, lw=0.3)
    bed.set_xlabel("deck coordinate s [mm] (toward +x)")
    bed.grid(True, lw=0.3)
    figure.suptitle(f"Screening {result.feed_rate:.3g} kg/s of feed")
    return figure


def plot_screening(result, profile, path: Union[str, Path]) -> Path:
    """Write :func:`screening_figure` to ``path`` atomically."""
    return save_figure(screening_figure(result, profile), path)
