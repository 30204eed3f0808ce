"""Workspace and singularities: the leg-rate Jacobian over a grid of platform poses."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pneuvib.exceptions import InvalidParameterError
from pneuvib.kinematics.inverse_kinematics import SINGULAR_CONDITION, InverseKinematics
from pneuvib.machine.parameters import Machine


@dataclass(frozen=True)
class WorkspaceMap:
    """The mechanism over a grid of CM positions at one tilt (world x–z plane, z up).

    Attributes:
        x: Grid x values [m], shape (nx,).
        z: Grid z values [m], shape (nz,).
        tilt: Platform tilt γ of every pose [rad].
        condition: Condition number of the leg-rate Jacobian (see
            :meth:`InverseKinematics.condition`), shape (nz, nx).
        reachable: Every stroke within the stroke limits, shape (nz, nx).
        singular: Condition number above ``SINGULAR_CONDITION``, shape (nz, nx).
    """

    x: np.ndarray
    z: np.ndarray
    tilt: float
    condition: np.ndarray
    reachable: np.ndarray
    singular: np.ndarray


def workspace_map(
    machine: Machine,
    *,
    x_range: tuple[float, float],
    z_range: tuple[float, float],
    tilt: float = 0.0,
    points: int = 121,
) -> WorkspaceMap:
    """Condition number and reachability on a points × points grid.

    Args:
        machine: The machine.
        x_range: (lowest, highest) CM x [m].
        z_range: (lowest, highest) CM z [m].
        tilt: Platform tilt [rad].
        points: Grid points per axis.
    """
    for key, (low, high) in (("x_range", x_range), ("z_range", z_range)):
        if not low < high:
            raise InvalidParameterError(key, (low, high), "(lowest, highest) with lowest < highest")
    if not (isinstance(points, int) and points >= 2):
        raise InvalidParameterError("points", points, "an integer >= 2")
    kinematics = InverseKinematics(machine)
    x = np.linspace(*x_range, points)
    z = np.linspace(*z_range, points)
    grid_x, grid_z = np.meshgrid(x, z)
    poses = np.column_stack([grid_x.ravel(), grid_z.ravel(), np.full(grid_x.size, tilt)])
    strokes = kinematics.lengths(poses) - kinematics.reference_length
    condition = kinematics.condition(poses)
    limits = machine.stroke_limits
    reachable = np.all((strokes >= limits.shortest) & (strokes <= limits.longest), axis=1)
    shape = grid_x.shape
    return WorkspaceMap(
        x=x,
        z=z,
        tilt=tilt,
        condition=condition.reshape(shape),
        reachable=reachable.reshape(shape),
        singular=(condition > SINGULAR_CONDITION).reshape(shape),
    )
