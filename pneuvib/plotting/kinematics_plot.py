"""Plots of the inverse kinematics (as the paper's MATLAB figures) and of the workspace."""

from __future__ import annotations

from pathlib import Path
from typing import Union

import numpy as np

from pneuvib.plotting.figure_file import new_figure, save_figure
from pneuvib.kinematics.inverse_kinematics import SINGULAR_CONDITION, KinematicsResult
from pneuvib.kinematics.workspace import WorkspaceMap


def same_motion_groups(result: KinematicsResult) -> list[list]:
    """Legs grouped by identical motion (the front/back pairs of a planar machine move alike)."""

    def alike(first, leg) -> bool:
        series = [(getattr(first, f), getattr(leg, f)) for f in ("stroke", "velocity", "acceleration")]
        series += list(zip(first.pivot_angles().values(), leg.pivot_angles().values()))
        return all(np.allclose(a, b, rtol=0.0, atol=1e-12) for a, b in series)

    groups: list[list] = []
    for leg in result.legs:
        for group in groups:
            if alike(group[0], leg):
                group.append(leg)
                break
        else:
            groups.append([leg])
    return groups


def kinematics_figure(result: KinematicsResult):
    """Strokes, the pivots' angles about their means, stroke velocities and accelerations over the
    motion, planar or spatial: a planar leg's inclination from +x, a spatial leg's universal joint's
    angles (about its leg frame's x, solid, and y, dashed).

    Legs that move alike (the front/back pairs) share one curve, labelled with all their names.
    """
    figure = new_figure(figsize=(10, 7))
    axes = figure.subplots(2, 2, sharex=True)
    time = result.motion.time
    degrees = 180.0 / np.pi
    first = result.legs[0].pivot_angles()
    panels = (
        (lambda leg: [leg.stroke * 1e3], "stroke [mm]"),
        (lambda leg: [(a - np.mean(a)) * degrees for a in leg.pivot_angles().values()], f"{', '.join(first)}\nabout the mean [deg]"),
        (lambda leg: [leg.velocity], "stroke velocity [m/s]"),
        (lambda leg: [leg.acceleration], "stroke acceleration [m/s²]"),
    )
    groups = same_motion_groups(result)
    for axis, (values, label) in zip(axes.flat, panels):
        for index, group in enumerate(groups):
            leg = group[0]
            names = " = ".join(member.name for member in group)
            same = " (same motion)" if len(group) > 1 else ""
            means = ", ".join(f"{np.degrees(np.mean(a)):.2f}°" for a in leg.pivot_angles().values())
            for k, curve in enumerate(values(leg)):
                axis.plot(
                    time, curve, "-" if k == 0 else "--", color=f"C{index}", label=f"{names}{same}, mean angles {means}" if k == 0 else None
                )
        axis.set_ylabel(label)
        axis.grid(True, lw=0.3)
    for axis in axes[1]:
        axis.set_xlabel("time t [s]")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    figure.legend(handles, labels, loc="outside lower center", ncol=min(3, len(groups)), fontsize="small")
    figure.suptitle("Inverse kinematics over one period (world frame, z up)")
    return figure


def plot_kinematics(result: KinematicsResult, path: Union[str, Path]) -> Path:
    """Write :func:`kinematics_figure` to ``path`` atomically."""
    return save_figure(kinematics_figure(result), path)


ANGLES = ("tilt", "rx", "ry", "rz")  # the charts' coordinates in radians


def workspace_figure(overview: WorkspaceMap, detail: WorkspaceMap):
    """Condition number with the reachable region and the singular set, wide and close up (each map's
    two coordinates, lengths in m and mm, angles in rad and mrad)."""
    figure = new_figure(figsize=(11, 4.8))
    axes = figure.subplots(1, 2)
    for axis, area, scale, unit in ((axes[0], overview, 1.0, ""), (axes[1], detail, 1e3, "m")):
        extent = [area.first[0] * scale, area.first[-1] * scale, area.second[0] * scale, area.second[-1] * scale]
        finite = np.where(np.isfinite(area.condition), area.condition, np.nan)
        image = axis.imshow(np.log10(finite), origin="lower", extent=extent, aspect="auto", cmap="viridis")
        grid_x, grid_z = np.meshgrid(area.first * scale, area.second * scale)
        if area.reachable.any():
            axis.contour(grid_x, grid_z, area.reachable.astype(float), levels=[0.5], colors="white", linewidths=1.5)
        singular = area.singular | ~np.isfinite(area.condition)
        if singular.any():
            axis.scatter(grid_x[singular], grid_z[singular], s=4, c="red", marker="s", label=f"singular (cond > {SINGULAR_CONDITION:g})")
            axis.legend(loc="upper right", fontsize="small")
        for label, name in ((axis.set_xlabel, area.axes[0]), (axis.set_ylabel, area.axes[1])):
            angle = name in ANGLES
            label(f"{'' if angle else 'CM '}{name} [{unit}{'rad' if angle else 'm'}]" + (" (up)" if name == "z" else ""))
        figure.colorbar(image, ax=axis, label="log10 condition number")
    axes[0].set_title("whole plane: reachable region (white) is small")
    axes[1].set_title("within the stroke limits (white outline)")
    return figure


def plot_workspace(overview: WorkspaceMap, detail: WorkspaceMap, path: Union[str, Path]) -> Path:
    """Write :func:`workspace_figure` to ``path`` atomically."""
    return save_figure(workspace_figure(overview, detail), path)
