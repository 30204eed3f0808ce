"""Heat map of a sweep output over two swept inputs, at fixed values of any others."""

from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence, Union

from pneuvib.plotting.figure_file import new_figure, save_figure

OUTPUT_UNITS = {"alpha_deg": "deg", "phase_x": "rad", "phase_z": "rad", "wall_s": "s"}  # the others are lengths [m]


def _label(key: str, units: Mapping[str, str]) -> str:
    unit = units.get(key, "-")
    return key if unit == "-" else f"{key} [{unit}]"


def sweep_figure(
    table, x: str, y: str, value: str, *, units: Mapping[str, str], fixed: Mapping[str, float] = (), unshown: Sequence[str] = ()
):
    """A pcolormesh of ``value`` on the (x, y) grid; a scatter for scattered (Latin hypercube) samples.

    Args:
        table: The rows to show (already cut to ``fixed``).
        x, y: The swept inputs on the axes.
        value: The output to colour.
        units: Unit of each input (SI, "-" when dimensionless).
        fixed: Other swept inputs held at one value, named in the title.
        unshown: Other swept inputs that vary over the scatter's samples (a Latin
            hypercube) and are not shown, named in the title.
    """
    figure = new_figure(figsize=(6.6, 5.2))
    axes = figure.subplots()
    pivot = table.pivot_table(index=y, columns=x, values=value, aggfunc="first")
    if pivot.size == len(table) and pivot.shape[0] > 1 and pivot.shape[1] > 1 and not unshown:
        mesh = axes.pcolormesh(pivot.columns, pivot.index, pivot.values, shading="nearest")
    else:
        mesh = axes.scatter(table[x], table[y], c=table[value], s=30)
    figure.colorbar(mesh, ax=axes, label=f"{value} [{OUTPUT_UNITS.get(value, 'm')}]")
    axes.ticklabel_format(style="sci", scilimits=(-3, 4))
    axes.set_xlabel(_label(x, units))
    axes.set_ylabel(_label(y, units))
    title = f"{value} over {len(table)} designs"
    if fixed:
        title += "\nat " + ", ".join(f"{k} = {v:.6g}" + ("" if units.get(k, "-") == "-" else f" {units[k]}") for k, v in fixed.items())
    if unshown:
        title += "\nnot shown, varying over the samples: " + ", ".join(unshown)
    axes.set_title(title, fontsize="medium")
    return figure


def plot_sweep(table, x: str, y: str, value: str, path: Union[str, Path], **kwargs) -> Path:
    """Write :func:`sweep_figure` to ``path`` atomically."""
    return save_figure(sweep_figure(table, x, y, value, **kwargs), path)
