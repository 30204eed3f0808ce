"""Workspace and singularities: the leg-rate Jacobian over a grid of two of the platform's coordinates.

Either mobility, by the machine's closed-form inverse kinematics (:func:`~pneuvib.kinematics.inverse_kinematics_of`):
the coordinates are its chart's, by name (``coordinate_names``: x, z and tilt on a planar machine;
x, y, z and the rotation vector's rx, ry and rz on a spatial one; world frame z up, SI units), the
others held at a pose (the reference pose, every stroke zero, unless given).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from pneuvib.exceptions import InputError
from pneuvib.kinematics.inverse_kinematics import SINGULAR_CONDITION

DEFAULT_SPAN = 0.02  # [m or rad] each side of the held pose, where no range is given


@dataclass(frozen=True)
class WorkspaceMap:
    """The mechanism over a grid of two of the platform's coordinates, the others held.

    Attributes:
        axes: The two coordinates varied, by the chart's names.
        first, second: Their grid values [m or rad], shapes (n1,), (n2,).
        pose: The held pose, the chart's coordinates, its varied entries at the grid's index points // 2.
        condition: The leg-rate Jacobian's condition number (the inverse kinematics' ``condition``), shape (n2, n1).
        reachable: Every stroke within the stroke limits, shape (n2, n1).
        singular: Condition number above ``SINGULAR_CONDITION``, shape (n2, n1).
    """

    axes: tuple
    first: np.ndarray
    second: np.ndarray
    pose: np.ndarray
    condition: np.ndarray
    reachable: np.ndarray
    singular: np.ndarray


def workspace_map(
    machine, axes: tuple = ("x", "z"), ranges: Optional[tuple] = None, *, pose: Optional[np.ndarray] = None, points: int = 121
) -> WorkspaceMap:
    """The condition number and reachability on a points × points grid of two coordinates.

    Args:
        machine: The machine, planar or spatial.
        axes: Two of its chart's ``coordinate_names``.
        ranges: Each axis' (lowest, highest) value [m or rad]; None: the held pose's ± ``DEFAULT_SPAN``.
        pose: The held pose [m, rad]; None: the reference pose (the CM at (0, H0), level).
        points: Grid points per axis, >= 2.

    Raises:
        InputError: An unknown or repeated axis, an empty range, a pose of another size, or too few points.
    """
    from pneuvib.kinematics import inverse_kinematics_of

    kinematics = inverse_kinematics_of(machine)
    names = kinematics.coordinate_names
    if len(axes) != 2 or len(set(axes)) != 2 or any(axis not in names for axis in axes):
        raise InputError("axes", list(axes), "two different of " + ", ".join(names))
    if not (isinstance(points, int) and points >= 2):
        raise InputError("points", points, "an integer >= 2")
    held = kinematics.reference_pose.copy() if pose is None else np.asarray(pose, dtype=float).copy()
    if held.shape != (len(names),):
        raise InputError("pose", list(np.ravel(held)), f"{len(names)} coordinates: " + ", ".join(names))
    i, j = (names.index(axis) for axis in axes)
    if ranges is None:
        ranges = tuple((held[k] - DEFAULT_SPAN, held[k] + DEFAULT_SPAN) for k in (i, j))
    for axis, (low, high) in zip(axes, ranges):
        if not low < high:
            raise InputError(f"ranges[{axis}]", (low, high), "(lowest, highest) with lowest < highest")
    first, second = (np.linspace(low, high, points) for low, high in ranges)
    held[i], held[j] = first[points // 2], second[points // 2]
    grid = np.tile(held, (points, points, 1))
    grid[..., i] = first[None, :]
    grid[..., j] = second[:, None]
    poses = grid.reshape(-1, len(held))
    strokes = kinematics.strokes(poses)
    limits = machine.stroke_limits
    reachable = np.all((strokes >= limits.shortest) & (strokes <= limits.longest), axis=1).reshape(points, points)
    condition = kinematics.condition(poses).reshape(points, points)
    return WorkspaceMap(tuple(axes), first, second, held, condition, reachable, ~(condition < SINGULAR_CONDITION))
