"""Forward kinematics: the platform pose from leg lengths, by Newton iteration on the closures."""

from __future__ import annotations

from typing import Mapping

import numpy as np

from pneuvib.exceptions import InputError
from pneuvib.model.assembly import assemble
from pneuvib.model.machine_model import MachineModel


def forward_kinematics(machine_model: MachineModel, lengths: Mapping[str, float], *, tolerance: float = 1e-12) -> np.ndarray:
    """Platform pose (x [m], z [m], γ [rad]) at which the named legs have the given lengths.

    Legs that share their line in the x–z plane with a named leg (the
    front/back pairs 1/3 and 4/6 of the reference machine) get the same
    length unless named themselves. The rest slide freely. Six consistent
    lengths, or three on distinct lines, fix the pose.

    Args:
        machine_model: The machine's model.
        lengths: Leg name → pivot-to-pivot length [m].
        tolerance: Largest closure violation accepted [m].

    Raises:
        InputError: A name is not a leg; or a length is not positive, or the legs given do not fix three degrees of freedom.
        ComputationError: No pose has these lengths (problem "assembly": the legs cannot be assembled).
    """
    layout = {leg.name: leg for leg in machine_model.layout.legs}
    for name, length in lengths.items():
        if name not in layout:
            raise InputError.unknown(f"legs.{name}", [f"legs.{leg}" for leg in layout])
        if not length > 0:
            raise InputError(f"lengths.{name}", length, "a length > 0 [m]")
    lines = {name: _line(leg) for name, leg in layout.items()}
    fixed = dict(lengths)
    for name, line in lines.items():
        if name not in fixed:
            partner = next((given for given in lengths if lines[given] == line), None)
            if partner is not None:
                fixed[name] = lengths[partner]
    if len({lines[name] for name in fixed}) < 3:
        raise InputError("lengths", sorted(lengths), "lengths of legs on at least 3 distinct lines in the x-z plane")
    model = machine_model.model
    q = machine_model.reference_configuration()
    slides = {leg.name: leg for leg in machine_model.legs}
    for name, length in fixed.items():
        q[slides[name].slide_q] = length - layout[name].reference_length
    locked = {slides[name].slide_v for name in fixed}
    free = [i for i in range(model.nv) if i not in locked]
    q = assemble(machine_model.chain, q, free_dofs=free, tolerance=tolerance)
    return machine_model.platform_pose(q)


def _line(leg) -> tuple:
    """A leg's line in the x–z plane: its base and platform pivots without y."""
    return (*np.round(leg.base_pivot_in_world[[0, 2]], 12), *np.round(leg.platform_pivot_in_platform[[0, 2]], 12))
