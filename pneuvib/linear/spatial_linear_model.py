"""Small vibrations of a spatial machine about its static equilibrium, in the platform's six coordinates.

The legs follow the platform pose y = (x, y, z [m], r_x, r_y, r_z [rad]: the CM's world position,
z up, and the rotation vector of its attitude) in closed form: for a leg from base pivot B to
platform pivot r + R(y) P, its vector in its leg frame (the universal joint's axes x, y and the
leg's z at the reference pose) gives the two universal angles θ_y = asin(u_x), θ_x = atan2(−u_y,
u_z) and the stroke |d| − L0, so every closure holds exactly (:meth:`configuration`). With
Q = ∂q/∂y (central differences in Pinocchio's tangent space), the reduced mass is Qᵀ M Q, the
stiffness −∂/∂y of Qᵀ (τ − g) at rest under the mean drive (central differences: the legs'
springs and their geometric stiffness under load), and the damping c Q_sᵀ Q_s from the legs'
dampers. The static equilibrium solves Qᵀ (τ − g) = 0 by Newton's method with least-squares
steps (a singular layout leaves a direction free, and keeps it at its reference value).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
from scipy.linalg import eigh

from pneuvib.exceptions import StaticEquilibriumError
from pneuvib.forces.leg_force_law import LegForceLaw
from pneuvib.machine.design_parameters import nominal_vector
from pneuvib.machine.spatial_machine import SpatialMachine
from pneuvib.model.spatial_machine_model import SpatialMachineModel
from pneuvib.urdf.machine_urdf import spatial_joint_names

COORDINATES = ("x", "y", "z", "rx", "ry", "rz")
STEP = 1e-6  # [m, rad] central differences in the pose
TOLERANCE = 1e-9  # [N, N m] largest generalised force at the static equilibrium, per unit of the weight
ITERATIONS = 30  # Newton steps allowed


class SpatialLinearModel:
    """The linearised dynamics of a spatial machine about its static pose (nominal design).

    Attributes:
        equilibrium: The static pose (x, y, z, r_x, r_y, r_z), shape (6,).
        mass, stiffness, damping: The reduced matrices in those coordinates, shape (6, 6).
    """

    def __init__(self, machine: SpatialMachine):
        self.machine = machine
        self.machine_model = SpatialMachineModel(machine)
        self.model = self.machine_model.model
        self.data = self.model.createData()
        self.law = LegForceLaw(machine)
        self.design = nominal_vector(machine)
        self._joints = [tuple(self.model.joints[self.model.getJointId(name)] for name in spatial_joint_names(leg.name)) for leg in machine.legs]
        self.reference = np.r_[self.machine_model.layout.platform_origin_in_world, 0.0, 0.0, 0.0]
        self.equilibrium = self._static_pose()
        self.mass, self.stiffness, self.damping = self._matrices(self.equilibrium)

    def configuration(self, pose: np.ndarray) -> np.ndarray:
        """q at the platform pose, every leg's joints in closed form (closures exact), shape (nq,)."""
        layout = self.machine_model.layout
        rotation = pin.exp3(np.asarray(pose[3:], dtype=float))
        q = pin.neutral(self.model)
        q[self.machine_model.platform_q] = np.r_[np.asarray(pose[:3]) - layout.platform_origin_in_world, pin.Quaternion(rotation).coeffs()]
        for leg, (first, second, slide) in zip(layout.legs, self._joints):
            local = leg.orientation.T @ (np.asarray(pose[:3]) + rotation @ leg.platform_pivot_in_platform - leg.base_pivot_in_world)
            length = float(np.linalg.norm(local))
            u = local / length
            q[first.idx_q], q[second.idx_q], q[slide.idx_q] = math.atan2(-u[1], u[2]), math.asin(u[0]), length - leg.reference_length
        return q

    def tangent(self, pose: np.ndarray) -> np.ndarray:
        """Q = ∂q/∂y in the tangent space, shape (nv, 6)."""
        columns = []
        for k in range(6):
            step = np.zeros(6)
            step[k] = STEP
            columns.append(pin.difference(self.model, self.configuration(pose - step), self.configuration(pose + step)) / (2 * STEP))
        return np.column_stack(columns)

    def generalised_force(self, pose: np.ndarray) -> np.ndarray:
        """Qᵀ (τ − g) at rest at ``pose`` under the mean drive: the net force on the six coordinates."""
        q = self.configuration(pose)
        slides = [slide for _, _, slide in self._joints]
        strokes = np.array([[q[s.idx_q] for s in slides]])
        tau = np.zeros(self.model.nv)
        tau[[s.idx_v for s in slides]] = self.law.forces(strokes, np.zeros_like(strokes), np.zeros(1), self.design, self.law.rest_auxiliary(self.design),
                                                        sinusoid=False)[0]
        return self.tangent(pose).T @ (tau - pin.computeGeneralizedGravity(self.model, self.data, q))

    def _static_pose(self) -> np.ndarray:
        pose = self.reference.copy()
        weight = pin.computeTotalMass(self.model) * np.linalg.norm(self.model.gravity.linear)
        step = np.zeros(6)
        for _ in range(ITERATIONS):
            force = self.generalised_force(pose)
            if np.max(np.abs(force)) < TOLERANCE * weight:
                return pose
            step = np.linalg.lstsq(self._stiffness(pose), force, rcond=1e-10)[0]
            pose = pose + step
        raise StaticEquilibriumError(float(np.max(np.abs(step))), ITERATIONS)

    def _stiffness(self, pose: np.ndarray) -> np.ndarray:
        columns = []
        for k in range(6):
            step = np.zeros(6)
            step[k] = STEP
            columns.append(-(self.generalised_force(pose + step) - self.generalised_force(pose - step)) / (2 * STEP))
        return np.column_stack(columns)

    def _matrices(self, pose: np.ndarray):
        q, tangent = self.configuration(pose), self.tangent(pose)
        mass = tangent.T @ pin.crba(self.model, self.data, q) @ tangent
        slides = tangent[[slide.idx_v for _, _, slide in self._joints]]
        damping = self.machine.supports.damping * slides.T @ slides
        return 0.5 * (mass + mass.T), self._stiffness(pose), damping

    def modes(self) -> tuple[np.ndarray, np.ndarray]:
        """(natural frequencies [Hz] ascending, mode shapes as columns, φᵀ M φ = 1, largest entry
        positive) of the undamped system; a negative ω² (an unstable direction) gives NaN, a zero
        one (a direction the layout leaves free) 0."""
        squared, shapes = eigh(0.5 * (self.stiffness + self.stiffness.T), self.mass)
        shapes = shapes * np.sign(shapes[np.argmax(np.abs(shapes), axis=0), np.arange(6)])
        with np.errstate(invalid="ignore"):
            return np.sqrt(squared) / (2.0 * math.pi), shapes
