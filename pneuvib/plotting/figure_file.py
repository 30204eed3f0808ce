"""Figures without pyplot state: safe in scripts, the CLI and notebooks alike."""

from __future__ import annotations

from pathlib import Path
from typing import Union

from pneuvib.atomic_file import FIGURE_SUFFIXES, atomic_path, check_output_path


def new_figure(**kwargs):
    """A matplotlib Figure (constrained layout) not registered with pyplot.

    Notebooks display it inline; :func:`save_figure` writes it.
    """
    from matplotlib.figure import Figure

    kwargs.setdefault("layout", "constrained")
    return Figure(**kwargs)


def save_figure(figure, path: Union[str, Path], dpi: int = 120) -> Path:
    """Write ``figure`` atomically; the format follows the suffix (one of ``FIGURE_SUFFIXES``).

    Raises:
        OutputError: The suffix is not a figure format, or the file cannot be written.
    """
    check_output_path(path, suffixes=FIGURE_SUFFIXES)
    with atomic_path(path) as temporary:
        figure.savefig(temporary, dpi=dpi)
    return Path(path)
