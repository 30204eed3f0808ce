"""The ellipse of an optimised design beside the nominal one, and the target it aimed at."""

from __future__ import annotations

from pathlib import Path
from typing import Union

import numpy as np

from pneuvib.plotting.figure_file import new_figure, save_figure


def design_figure(nominal, result, *, objective: str = "xa", relative_bounds: float = 0.3):
    """Nominal and optimum CM ellipses about their centres (world x–z plane, z up) [mm].

    Args:
        nominal: The periodic steady state at the nominal design.
        result: A :class:`~pneuvib.optimisation.DesignResult`; its target, if any, is drawn too, and
            a convey problem's goal and deck velocities are named.
        objective: The paper problem's maximised output ("xa" or "a"), which labels its curves.
        relative_bounds: The paper problem's box half-width, for its title.
    """
    figure = new_figure(figsize=(6.4, 5.4))
    axes = figure.subplots()
    for label, state in (("nominal", nominal), ("optimum", result.steady_state)):
        e = state.ellipse
        outline = e.points() * 1e3
        if result.problem != "paper":
            measure = f"a = {e.a * 1e3:.3f} mm, b = {e.b * 1e3:.3f} mm, α1 = {e.alpha_deg:.1f}°"
        else:
            measure = f"{objective} = {getattr(e, objective) * 1e3:.3f} mm"
        axes.plot(outline[:, 0], outline[:, 1], label=f"{label}: {measure}")
    if result.problem == "target":
        target = result.target
        tilt = 0.0 if target.alpha is None else target.alpha
        theta = np.linspace(0.0, 2.0 * np.pi, 200)
        rotation = np.array([[np.cos(tilt), -np.sin(tilt)], [np.sin(tilt), np.cos(tilt)]])
        points = np.column_stack([target.a * np.cos(theta), target.b * np.sin(theta)]) @ rotation.T * 1e3
        free = " (α1 free, drawn at 0°)" if target.alpha is None else f", α1 = {np.degrees(target.alpha):.1f}°"
        axes.plot(
            points[:, 0], points[:, 1], "k--", lw=1.2, label=f"target: a = {target.a * 1e3:.3f} mm, b = {target.b * 1e3:.3f} mm{free}"
        )
        axes.set_title(f"Target problem: {result.verdict}")
    elif result.problem == "screen":
        c = result.screening_summary()
        design, unit = c["design"], " kg/s" if c["objective"] == "capacity" else ""
        figure_text = "none" if design[c["objective"]] is None else f"{design[c['objective']]:.4g}{unit}"
        axes.set_title(
            f"Screen problem: {c['verdict']}; {c['objective']} {figure_text} at the optimum\n"
            f"conveying {c['velocity_range'][0] * 1e3:.2f} to {c['velocity_range'][1] * 1e3:.2f} mm/s along the deck",
            fontsize="medium",
        )
    elif result.problem == "convey":
        c = result.conveying_summary()
        low, high = (v * 1e3 for v in c["velocity_range"])
        axes.set_title(
            f"Convey problem: {c['verdict']}; target {c['target_velocity'] * 1e3:g} mm/s at every deck point\n"
            f"optimum: {low:.2f} to {high:.2f} mm/s along the deck (mean {c['mean_conveying_velocity'] * 1e3:.2f} mm/s), "
            f"throw number {c['throw_range'][0]:.2f} to {c['throw_range'][1]:.2f}",
            fontsize="medium",
        )
    else:
        axes.set_title(f"Paper problem: maximise {objective} within ±{relative_bounds * 100:g} % of nominal")
    axes.set_aspect("equal", adjustable="datalim")
    axes.set_xlabel("x − x̄ [mm] (world x)")
    axes.set_ylabel("z − z̄ [mm] (world z, up)")
    axes.grid(True, lw=0.3)
    axes.legend(fontsize="small")
    return figure


def plot_design(nominal, result, path: Union[str, Path], **kwargs) -> Path:
    """Write :func:`design_figure` to ``path`` atomically."""
    return save_figure(design_figure(nominal, result, **kwargs), path)
