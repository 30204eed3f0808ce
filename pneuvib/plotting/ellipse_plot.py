"""Plot of the CM trajectory with its steady-state ellipse (matplotlib)."""

from __future__ import annotations

from pathlib import Path
from typing import Union

import numpy as np

from pneuvib.plotting.figure_file import new_figure, save_figure
from pneuvib.steady_state.time_domain import SteadyState


def steady_state_figure(steady_state: SteadyState):
    """The CM path (transient and steady) and the fitted ellipse.

    Axes are the CM's displacement from the centre of oscillation in the world
    x–z plane (z up) [mm].
    """
    millimetres = 1e3
    relative = (steady_state.trajectory.cm - steady_state.mean) * millimetres
    steady = (steady_state.last_period().cm - steady_state.mean) * millimetres
    ellipse = steady_state.ellipse
    outline = ellipse.points() * millimetres
    figure = new_figure(figsize=(6.4, 5.4))
    axes = figure.subplots()
    axes.plot(relative[:, 0], relative[:, 1], color="0.75", lw=0.8, label="transient from rest")
    axes.plot(steady[:, 0], steady[:, 1], color="tab:blue", lw=2.0, label="steady period")
    axes.plot(outline[:, 0], outline[:, 1], "--", color="tab:red", lw=1.2, label="first-harmonic ellipse")
    direction = np.array([np.cos(ellipse.alpha), np.sin(ellipse.alpha)]) * ellipse.a * millimetres
    axes.plot([-direction[0], direction[0]], [-direction[1], direction[1]], ":", color="tab:red", lw=1.0)
    axes.set_aspect("equal", adjustable="datalim")
    axes.set_xlabel("x − x̄ [mm]  (world x)")
    axes.set_ylabel("z − z̄ [mm]  (world z, up)")
    axes.set_title(
        f"Platform CM: a = {ellipse.a * millimetres:.3f} mm, b = {ellipse.b * millimetres:.3f} mm, α1 = {ellipse.alpha_deg:.1f}°"
    )
    axes.grid(True, lw=0.3)
    axes.legend(loc="best", fontsize="small")
    return figure


def plot_steady_state(steady_state: SteadyState, path: Union[str, Path]) -> Path:
    """Write :func:`steady_state_figure` to ``path`` atomically."""
    return save_figure(steady_state_figure(steady_state), path)
