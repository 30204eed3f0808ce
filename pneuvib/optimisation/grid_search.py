"""Design of experiments: the objective on a full grid of periodic steady states, as ADAMS would run it."""

from __future__ import annotations

import itertools
import operator
import time as clock
from dataclasses import dataclass
from typing import Callable, Optional, Union

import numpy as np

from pneuvib.steady_state.periodic_orbit import PeriodicOrbit, PeriodicSteadyState
from pneuvib.ellipse.ellipse import LENGTH_OUTPUTS
from pneuvib.machine.design_parameters import NAMES, nominal_vector
from pneuvib.progress import Progress, ProgressCallback
from pneuvib.exceptions import InputError

Score = Callable[[PeriodicSteadyState], float]


@dataclass(frozen=True)
class GridResult:
    """The best grid point.

    Attributes:
        best_design: Design parameter name → value.
        best_objective: Objective there (an ellipse field [m], or the score).
        values: Objective at every grid point, shape (n, n, …).
        axes: Design parameter name → grid values.
        designs: Number of periodic solves.
        evaluations: Reduced-dynamics evaluations, each with its Jacobian.
        failures: Grid points whose periodic solve did not converge.
        wall_s: Wall time [s].
    """

    best_design: dict
    best_objective: float
    values: np.ndarray
    axes: dict
    designs: int
    evaluations: int
    failures: int
    wall_s: float


def grid_search(
    orbit: PeriodicOrbit,
    bounds: dict,
    points: int,
    objective: Union[str, Score] = "xa",
    progress: Optional[ProgressCallback] = None,
    *,
    resonance_margin: float = 0.0,
) -> GridResult:
    """Maximise ``objective`` on a points^d grid over ``bounds``.

    Args:
        orbit: Periodic-orbit solver of the machine.
        bounds: Design parameter name → (lower, upper), in physical units.
        points: Grid points per parameter (>= 2; the box corners are included).
        objective: "xa", "za", "a" or "b", or any score of the steady state
            (e.g. minus a target's squared error, −inf where infeasible).
        progress: Called after each grid point.
        resonance_margin: Leave out (NaN in ``values``, not solved) the designs whose drive is
            within this fraction of a natural frequency, as the design problems' constraint does
            (:mod:`pneuvib.optimisation.resonance_margin`); 0 keeps every design.

    Raises:
        InputError: A bad objective or number of points, or a margin no grid design keeps.
    """
    if isinstance(objective, str):
        if objective not in LENGTH_OUTPUTS:
            raise InputError("objective", objective, "one of " + ", ".join(LENGTH_OUTPUTS))
        score = operator.attrgetter(f"ellipse.{objective}")
    else:
        score = objective
    if not (isinstance(points, int) and points >= 2):
        raise InputError("points", points, "an integer >= 2")
    names = list(bounds)
    axes = {name: np.linspace(*bounds[name], points) for name in names}
    indices = [NAMES.index(name) for name in names]
    nominal = nominal_vector(orbit.machine)
    values = np.full((points,) * len(names), np.nan)
    start, evaluations = clock.perf_counter(), orbit.dynamics.evaluations
    guess, failures = None, 0
    total = values.size
    positions = list(itertools.product(range(points), repeat=len(names)))
    designs = np.tile(nominal, (total, 1))
    for column, (name, index) in enumerate(zip(names, indices)):
        designs[:, index] = axes[name][[position[column] for position in positions]]
    keeps = np.ones(total, dtype=bool)
    if resonance_margin > 0.0:
        from pneuvib.optimisation.resonance_margin import ResonanceMargins

        keeps = np.all(ResonanceMargins(orbit.dynamics, resonance_margin).margins(designs) >= 0.0, axis=1)
        if not keeps.any():
            raise InputError("resonance_margin", resonance_margin, "a margin that some design of the grid keeps, or 0")
    for count, (position, p, kept) in enumerate(zip(positions, designs, keeps)):
        if not kept:
            continue
        state = orbit.solve(p, guess=guess)
        if state.success:
            guess = state.state
            values[position] = score(state)
        else:
            failures += 1
        if progress is not None:
            progress(Progress(count + 1, total, "grid designs"))
    best = np.unravel_index(np.nanargmax(values), values.shape)
    return GridResult(
        best_design={name: float(axes[name][k]) for name, k in zip(names, best)},
        best_objective=float(values[best]),
        values=values,
        axes=axes,
        designs=total,
        evaluations=orbit.dynamics.evaluations - evaluations,
        failures=failures,
        wall_s=clock.perf_counter() - start,
    )
