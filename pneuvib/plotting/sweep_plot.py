"""Heat map of a sweep output over two swept inputs (averaged over any others)."""

from __future__ import annotations

from pathlib import Path
from typing import Union

from pneuvib.plotting.figure_file import new_figure, save_figure

UNITS = {"alpha_deg": "deg", "phase_x": "rad", "phase_z": "rad", "wall_s": "s"}


def sweep_figure(table, x: str, y: str, value: str):
    """A pcolormesh of ``value`` on the (x, y) grid; a scatter for scattered (Latin hypercube) samples."""
    figure = new_figure(figsize=(6.4, 5))
    axes = figure.subplots()
    pivot = table.pivot_table(index=y, columns=x, values=value, aggfunc="mean")
    if pivot.size == len(table.groupby([x, y])) and pivot.shape[0] > 1 and pivot.shape[1] > 1:
        mesh = axes.pcolormesh(pivot.columns, pivot.index, pivot.values, shading="nearest")
    else:
        mesh = axes.scatter(table[x], table[y], c=table[value], s=30)
    figure.colorbar(mesh, ax=axes, label=f"{value} [{UNITS.get(value, 'm')}]")
    axes.ticklabel_format(style="sci", scilimits=(-3, 4))
    axes.set_xlabel(x)
    axes.set_ylabel(y)
    axes.set_title(f"{value} over {len(table)} designs")
    return figure


def plot_sweep(table, x: str, y: str, value: str, path: Union[str, Path]) -> Path:
    """Write :func:`sweep_figure` to ``path`` atomically."""
    return save_figure(sweep_figure(table, x, y, value), path)
