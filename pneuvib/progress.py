"""The one progress report of long runs: sweeps, time simulations, optimisations and grids."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Mapping, Optional


@dataclass(frozen=True)
class Progress:
    """How far a long run has come.

    Attributes:
        done: Steps finished (designs stored, periods simulated, iterations, grid points).
        total: Steps in the run, or None when it ends on convergence.
        unit: What a step is, e.g. "designs stored" or "periods".
        figures: What the step found, by name (e.g. {"change": 3e-7}); JSON-ready values.
    """

    done: int
    total: Optional[int]
    unit: str
    figures: Mapping[str, object] = field(default_factory=dict)


ProgressCallback = Callable[[Progress], None]
