"""Pinocchio's inverse dynamics (RNEA) as CasADi SX expressions, for compiled dynamics.

PyPI's ``pin`` has no ``pinocchio.casadi``, so this module writes the
recursive Newton–Euler algorithm over a Pinocchio model's own tree: its joint
types, joint placements, inertias and gravity, in Pinocchio's conventions
(spatial vectors linear part first, each body's velocity and force in its
joint frame, a planar joint's and a free flyer's velocity in that frame, and
the base accelerating at −g). The model's numbers become SX constants, so
the zero entries of the placements fold away and the expression stays small
(about 360 instructions for the planar machine's 13 joints). With
``parametric=True`` the nonzero entries of the placements and inertias are
instead the entries of one SX symbol, ``parameters``: one expression then
serves every model of the same tree whose zeros fall where this one's do
(:meth:`SymbolicInverseDynamics.values` gives such a model's vector), which
is how a geometry sweep shares one compiled Function.

The joint types are the ones the machines' URDFs give: revolute about a frame
axis (``RX``, ``RY``, ``RZ``), prismatic along one (``PX``, ``PY``, ``PZ``),
``Planar`` (q = (x, y, cos θ, sin θ)) and ``FreeFlyer`` (q = (p, quaternion
x, y, z, w), unit). The tests hold the expression to Pinocchio's ``rnea`` on
seeded random states, to round-off.
"""

from __future__ import annotations

import casadi
import numpy as np
import pinocchio as pin

from pneuvib.exceptions import InputError

ROUND_OFF = 1e-14  # placement and inertia entries below this are exact zeros written with round-off (cos(π/2) = 6e-17)
AXIS_JOINTS = {f"JointModel{kind}{axis}": (kind, index) for kind in "RP" for index, axis in enumerate("XYZ")}  # kind, axis
SUPPORTED_JOINTS = (*AXIS_JOINTS, "JointModelPlanar", "JointModelFreeFlyer")


def _constant(values) -> np.ndarray:
    values = np.array(values, dtype=float)
    values[np.abs(values) < ROUND_OFF] = 0.0
    return values


def _cross(a, b):
    return casadi.vertcat(a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _axis_rotation(axis: int, cosine, sine):
    rotation = casadi.SX.eye(3)
    i, j = ((1, 2), (2, 0), (0, 1))[axis]
    rotation[i, i], rotation[j, j], rotation[i, j], rotation[j, i] = cosine, cosine, -sine, sine
    return rotation


def _quaternion_rotation(x, y, z, w):
    return casadi.vertcat(
        casadi.horzcat(1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)),
        casadi.horzcat(2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)),
        casadi.horzcat(2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)),
    )


def _numbers(model: pin.Model) -> list[np.ndarray]:
    """Each joint's placement and inertia entries, flat, in the order (rotation, translation, mass,
    lever, rotational inertia), round-off zeros made exact: one array per joint (without the universe)."""
    numbers = []
    for j in range(1, model.njoints):
        placement, inertia = model.jointPlacements[j], model.inertias[j]
        numbers.append(
            _constant(
                np.concatenate([placement.rotation.ravel(), placement.translation, [inertia.mass], inertia.lever, inertia.inertia.ravel()])
            )
        )
    return numbers


class SymbolicInverseDynamics:
    """τ = RNEA(q, v, a) of a Pinocchio model, as CasADi SX.

    Args:
        model: The Pinocchio model (its numbers are copied: a later change to it is not seen).
        parametric: Take the nonzero placement and inertia entries from the symbol ``parameters``
            instead of as constants (see the module's notes).

    Attributes:
        parameters: The symbol of those entries (parametric), else None.
        structure: The tree (joint types, parents) and the nonzero pattern, hashable: models of
            one structure share a parametric expression.

    Raises:
        InputError: A joint type this module does not write (``SUPPORTED_JOINTS``).
    """

    def __init__(self, model: pin.Model, *, parametric: bool = False):
        self.nq, self.nv = model.nq, model.nv
        self.gravity = _constant(model.gravity.linear)
        numbers = _numbers(model)
        self._masks = [entries != 0.0 for entries in numbers]
        kinds = []
        for j in range(1, model.njoints):
            kind = model.joints[j].shortname()
            if kind not in SUPPORTED_JOINTS:
                raise InputError(f"joint '{model.names[j]}'", kind, "one of " + ", ".join(SUPPORTED_JOINTS))
            kinds.append(kind)
        self.structure = (tuple(kinds), tuple(model.parents), tuple(mask.tobytes() for mask in self._masks))
        self.parameters = casadi.SX.sym("tree", int(sum(mask.sum() for mask in self._masks))) if parametric else None
        self.joints, offset = [], 0
        for j, (kind, entries, mask) in enumerate(zip(kinds, numbers, self._masks), start=1):
            if parametric:
                symbolic, count = casadi.SX.zeros(len(entries)), int(mask.sum())
                symbolic[np.flatnonzero(mask).tolist()] = self.parameters[offset : offset + count]
                entries, offset = symbolic, offset + count
            joint = model.joints[j]
            self.joints.append(
                {
                    "kind": kind,
                    "parent": model.parents[j],
                    "q": joint.idx_q,
                    "v": joint.idx_v,
                    "nv": joint.nv,
                    "rotation": casadi.reshape(entries[0:9], 3, 3).T if parametric else entries[0:9].reshape(3, 3),
                    "translation": entries[9:12],
                    "mass": entries[12] if parametric else float(entries[12]),
                    "lever": entries[13:16],
                    "inertia": casadi.reshape(entries[16:25], 3, 3).T if parametric else entries[16:25].reshape(3, 3),
                }
            )

    def values(self, model: pin.Model) -> "np.ndarray | None":
        """The ``parameters`` vector of another model of this tree, or None when its tree differs
        or it has a nonzero entry where this model has a zero (its expression would drop it)."""
        if model.njoints - 1 != len(self._masks) or tuple(model.parents) != self.structure[1]:
            return None
        numbers = _numbers(model)
        if any(np.any(entries[~mask]) for entries, mask in zip(numbers, self._masks)):
            return None
        return np.concatenate([entries[mask] for entries, mask in zip(numbers, self._masks)])

    @staticmethod
    def _motion(joint: dict, q):
        """The joint's transform (R, p) child in parent-joint frame at q, and its motion subspace S (6, nv_j)."""
        kind, iq = joint["kind"], joint["q"]
        subspace = np.zeros((6, joint["nv"]))
        if kind in AXIS_JOINTS:
            revolute_or_prismatic, axis = AXIS_JOINTS[kind]
            if revolute_or_prismatic == "R":
                rotation, translation = _axis_rotation(axis, casadi.cos(q[iq]), casadi.sin(q[iq])), casadi.SX.zeros(3)
                subspace[3 + axis, 0] = 1.0
            else:
                rotation, translation = casadi.SX.eye(3), casadi.SX.zeros(3)
                translation[axis] = q[iq]
                subspace[axis, 0] = 1.0
        elif kind == "JointModelPlanar":
            rotation, translation = _axis_rotation(2, q[iq + 2], q[iq + 3]), casadi.vertcat(q[iq], q[iq + 1], 0.0)
            subspace[0, 0] = subspace[1, 1] = subspace[5, 2] = 1.0
        else:  # free flyer
            rotation, translation = _quaternion_rotation(q[iq + 3], q[iq + 4], q[iq + 5], q[iq + 6]), q[iq : iq + 3]
            subspace = np.eye(6)
        placement_rotation, placement_translation = joint["rotation"], joint["translation"]
        return placement_rotation @ rotation, placement_translation + placement_rotation @ translation, subspace

    def __call__(self, q, v, a):
        """τ (nv,) for q (nq,), v (nv,), a (nv,): CasADi SX (or numbers, evaluated symbolically)."""
        return self.with_base_wrench(q, v, a)[0]

    def with_base_wrench(self, q, v, a) -> tuple:
        """(τ, the wrench the base puts into the machine through its joints): the sum of the root
        joints' subtree wrenches, in world axes about the world origin, (force (3) [N], moment (3)
        [N m]), as Pinocchio's ``data.f`` of the root joints moved to the world. The closures are
        internal, so it is the whole moving system's Newton–Euler balance."""
        frames, velocities, accelerations, forces = [], [casadi.SX.zeros(6)], [casadi.vertcat(-self.gravity, np.zeros(3))], []
        for joint in self.joints:
            rotation, translation, subspace = self._motion(joint, q)
            parent = joint["parent"]
            columns = slice(joint["v"], joint["v"] + joint["nv"])
            joint_velocity, joint_acceleration = subspace @ v[columns], subspace @ a[columns]

            def to_child(motion):  # the parent's motion in this joint's frame
                return casadi.vertcat(rotation.T @ (motion[:3] - _cross(translation, motion[3:])), rotation.T @ motion[3:])

            velocity = to_child(velocities[parent]) + joint_velocity
            acceleration = (
                to_child(accelerations[parent])
                + joint_acceleration
                + casadi.vertcat(
                    _cross(velocity[3:], joint_velocity[:3]) + _cross(velocity[:3], joint_velocity[3:]),
                    _cross(velocity[3:], joint_velocity[3:]),
                )
            )
            mass, lever, inertia = joint["mass"], joint["lever"], joint["inertia"]

            def times_inertia(motion):
                linear = mass * (motion[:3] - _cross(lever, motion[3:]))
                return casadi.vertcat(linear, inertia @ motion[3:] + _cross(lever, linear))

            momentum = times_inertia(velocity)
            force = times_inertia(acceleration) + casadi.vertcat(
                _cross(velocity[3:], momentum[:3]), _cross(velocity[3:], momentum[3:]) + _cross(velocity[:3], momentum[:3])
            )
            frames.append((rotation, translation, subspace, columns, parent))
            velocities.append(velocity)
            accelerations.append(acceleration)
            forces.append(force)
        tau, base = casadi.SX.zeros(self.nv), casadi.SX.zeros(6)
        for index in range(len(self.joints) - 1, -1, -1):
            rotation, translation, subspace, columns, parent = frames[index]
            force = forces[index]
            tau[columns] = subspace.T @ force
            linear = rotation @ force[:3]
            in_parent = casadi.vertcat(linear, rotation @ force[3:] + _cross(translation, linear))
            if parent > 0:
                forces[parent - 1] = forces[parent - 1] + in_parent
            else:
                base = base + in_parent
        return tau, base
