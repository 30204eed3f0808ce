"""Plot of the CM trajectory with its steady-state ellipse (matplotlib), planar or spatial."""

from __future__ import annotations

from pathlib import Path
from typing import Union

import numpy as np

from pneuvib.plotting.figure_file import new_figure, save_figure
from pneuvib.steady_state.steady_motion import SteadyState


def steady_state_figure(steady_state: SteadyState):
    """A machine's steady state: where the CM moves in the world x–z plane only, its path (the time
    route's transient too) and the fitted ellipse, as the CM's displacement from the centre of
    oscillation (z up) [mm]; where it moves in 3-D, :func:`spatial_steady_state_figure`."""
    if steady_state.spatial:
        return spatial_steady_state_figure(steady_state)
    millimetres = 1e3
    x_axis, _, z_axis = steady_state.cm_axes
    steady = (steady_state.period_poses(97)[:, [x_axis, z_axis]] - steady_state.mean) * millimetres
    steady = np.vstack([steady, steady[:1]])
    ellipse = steady_state.ellipse
    outline = ellipse.points() * millimetres
    figure = new_figure(figsize=(6.4, 5.4))
    axes = figure.subplots()
    if steady_state.trajectory is not None:
        relative = (steady_state.trajectory.platform_pose[:, [x_axis, z_axis]] - steady_state.mean) * millimetres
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


def spatial_steady_state_figure(steady_state: SteadyState):
    """A steady state whose CM moves in 3-D, drawn through its period's Fourier series: the CM's
    displacement from its centre of oscillation [mm] in the world's three coordinate planes, with
    its first-harmonic ellipse, and the attitude's rotation vector over the period [mrad]."""
    millimetres = 1e3
    times = np.linspace(0.0, 2.0 * np.pi / steady_state.period.angular_frequency, 97)
    poses = steady_state.period.at(times)
    relative = (poses[:, list(steady_state.cm_axes)] - steady_state.cm_mean) * millimetres
    turning = np.array([steady_state.turns(pose) for pose in poses]) - steady_state.mean_rotation  # a held turn 0
    theta = np.linspace(0.0, 2.0 * np.pi, 97)
    outline = steady_state.cm_amplitude * np.cos(theta[:, None] + steady_state.cm_phase) * millimetres
    figure = new_figure(figsize=(10, 7.5))
    grid = figure.subplots(2, 2)
    for axes, (i, j) in zip(grid.flat[:3], ((0, 2), (1, 2), (0, 1))):
        axes.plot(relative[:, i], relative[:, j], color="tab:blue", lw=2.0, label="steady period")
        axes.plot(outline[:, i], outline[:, j], "--", color="tab:red", lw=1.2, label="first-harmonic ellipse")
        axes.set_aspect("equal", adjustable="datalim")
        axes.set_xlabel(f"{'xyz'[i]} − {'xyz'[i]}̄ [mm]")
        axes.set_ylabel(f"{'xyz'[j]} − {'xyz'[j]}̄ [mm]")
        axes.grid(True, lw=0.3)
    grid[0, 0].legend(loc="best", fontsize="small")
    turns = grid[1, 1]
    for k, axis in enumerate("xyz"):
        turns.plot(times * 1e3, turning[:, k] * 1e3, label=f"about {axis}")
    turns.set_xlabel("t [ms] over one period")
    turns.set_ylabel("rotation vector − its mean [mrad]")
    turns.grid(True, lw=0.3)
    turns.legend(loc="best", fontsize="small")
    figure.suptitle(
        f"Platform CM: a = {steady_state.a * millimetres:.3f} mm, b = {steady_state.b * millimetres:.3f} mm (world frame, z up)"
    )
    return figure
