"""The machine's dynamics in its three independent coordinates, with exact derivatives.

State y = (x, z, γ, ẏ): the platform CM's world position in the x–z plane
(z up), its tilt, and their rates. The legs follow from the closed-form chart
q(y) (:mod:`pneuvib.model.pose_chart`), whose tangent map Q = ∂q/∂y spans the
closure Jacobian's null space; with v = Q ẏ and a = Q ÿ + b, projecting
Pinocchio's inverse dynamics onto it eliminates the closure forces:

    Qᵀ M Q ÿ = Qᵀ (τ − RNEA(q, v, b)).

Differentiating Qᵀ (RNEA(q, v, a) − τ) = 0 gives the exact Jacobians, from
``computeRNEADerivatives`` at the solution and the chart's derivatives:

    M_r ∂ÿ/∂ẏ = −Qᵀ [(∂RNEA/∂v − ∂τ/∂v) Q + M ∂b/∂ẏ],
    M_r ∂ÿ/∂y = −(∂Q/∂y)ᵀ λ − Qᵀ [(∂RNEA/∂q − ∂τ/∂q) Q + (∂RNEA/∂v − ∂τ/∂v) ∂v/∂y
                                  + M ((∂Q/∂y) ÿ + ∂b/∂y)],

with λ = RNEA(q, v, a) − τ the closure forces in joint space. Every call is
batched over samples (one Pinocchio pass per sample, the algebra vectorised).
The leg forces τ and their derivatives come from the one force law
(:mod:`pneuvib.forces`), so linear or gas springs and the ideal or the
chamber drive all run here; the chambers' pressures w are auxiliary states
with ẇ(y, ẏ, t, w; p) beside ÿ. Design parameters p = (F0 [N], Δφ [rad],
k [N/m], c [N s/m], ω [rad/s]) (:mod:`pneuvib.machine.design_parameters`).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, fields
from typing import Optional

import numpy as np
import pinocchio as pin

from pneuvib.dynamics.reduced_expressions import CompiledFunctions
from pneuvib.forces.leg_force_law import LegForceLaw, compiles
from pneuvib.machine.design_parameters import nominal_vector
from pneuvib.machine.layout import MachineLayout
from pneuvib.machine.parameters import Machine
from pneuvib.model.machine_model import MachineModel
from pneuvib.model.pose_chart import PoseChart
from pneuvib.model.symbolic_inverse_dynamics import SymbolicInverseDynamics


@dataclass(frozen=True)
class ReducedDerivatives:
    """ÿ = platform accelerations, the auxiliary rates ẇ, and their Jacobians (a auxiliary states,
    n_a actuators; a = 0 without chambers).

    Attributes:
        acceleration: (ẍ, z̈, γ̈), shape (3,).
        d_pose: ∂/∂(x, z, γ), shape (3, 3).
        d_rate: ∂/∂(ẋ, ż, γ̇), shape (3, 3).
        d_time: ∂/∂t, shape (3,).
        d_parameters: ∂/∂p, shape (3, 5).
        d_auxiliary: ∂/∂w, shape (3, a).
        d_wave: ∂/∂(each actuator's drive wave sin(ωt − φ)), shape (3, n_a).
        auxiliary_rate: ẇ, shape (a,).
        auxiliary_d_pose, auxiliary_d_rate: ∂ẇ/∂y, ∂ẇ/∂ẏ, shape (a, 3).
        auxiliary_d_time: ∂ẇ/∂t, shape (a,).
        auxiliary_d_parameters: ∂ẇ/∂p, shape (a, 5).
        auxiliary_d_auxiliary: ∂ẇ/∂w, shape (a, a).
        auxiliary_d_wave: ∂ẇ/∂(drive waves), shape (a, n_a).
        strokes: Leg strokes [m], shape (n_legs,).
        d_strokes: ∂strokes/∂pose, shape (n_legs, 3).
        tangent: ∂q/∂pose in the tangent space, shape (nv, 3).
        d_tau: ∂ÿ/∂τ, platform accelerations per joint force, shape (3, nv).
        reduced_mass: Qᵀ M Q, the platform's apparent inertia [kg, kg m, kg m²], shape (3, 3).
        configuration: The assembled q, shape (nq,).
    """

    acceleration: np.ndarray
    d_pose: np.ndarray
    d_rate: np.ndarray
    d_time: np.ndarray
    d_parameters: np.ndarray
    d_auxiliary: np.ndarray
    d_wave: np.ndarray
    auxiliary_rate: np.ndarray
    auxiliary_d_pose: np.ndarray
    auxiliary_d_rate: np.ndarray
    auxiliary_d_time: np.ndarray
    auxiliary_d_parameters: np.ndarray
    auxiliary_d_auxiliary: np.ndarray
    auxiliary_d_wave: np.ndarray
    strokes: np.ndarray
    d_strokes: np.ndarray
    tangent: np.ndarray
    d_tau: np.ndarray
    reduced_mass: np.ndarray
    configuration: np.ndarray

    def sample(self, index: int) -> "ReducedDerivatives":
        """Sample ``index`` of a batch from :meth:`ReducedMachineDynamics.evaluate_samples`."""
        return ReducedDerivatives(**{f.name: getattr(self, f.name)[index] for f in fields(self)})


class ReducedMachineDynamics(CompiledFunctions):
    """Platform accelerations (and chamber-pressure rates) from pose, rates, time, auxiliary states and design.

    Args:
        machine: The machine, with any spring and drive model.
        machine_model: Its Pinocchio model, if already built (see :meth:`with_geometry`).
    """

    def __init__(self, machine: Machine, machine_model: Optional[MachineModel] = None):
        self.machine = machine
        self.machine_model = MachineModel(machine) if machine_model is None else machine_model
        self.chart = PoseChart(self.machine_model)
        self.law = LegForceLaw(machine)
        mm = self.machine_model
        self.model = mm.model
        self.data = mm.model.createData()
        self.nv = mm.model.nv
        self.slide_q = np.array([leg.slide_q for leg in mm.legs])
        self.slide_v = np.array([leg.slide_v for leg in mm.legs])
        self.auxiliary_size = self.law.auxiliary_size
        self.reference_pose = np.array([0.0, machine.geometry.pivot_height, 0.0])
        self.coordinates = 3  # the platform's (x, z, γ)
        self.evaluations = 0
        self._reference_basis = self._rest_at_reference_basis()

    @functools.cached_property
    def structure(self) -> tuple:
        """What this machine's compiled rest Functions fix, hashable: the chart's topology, the
        Pinocchio tree and the zeros of its placements and inertias, the force law's structure and
        gravity. Machines of equal structure share :attr:`parametric_rest`, fed :meth:`machine_values`."""
        return (self.chart.topology, self._tree.structure, self.law.structure, tuple(self._tree.gravity))

    @functools.cached_property
    def _tree(self) -> SymbolicInverseDynamics:
        return SymbolicInverseDynamics(self.model)

    def machine_values(self, machine: Optional[Machine] = None) -> Optional[np.ndarray]:
        """The ``machine`` input of :attr:`parametric_rest` for this machine (None) or another one:
        the chart's geometry (:meth:`PoseChart.geometry_of`), the tree's placement and inertia entries
        (:meth:`SymbolicInverseDynamics.values`) and the force law's constants; None when ``machine``
        is not of this one's structure (another tree, a zero of the tree where this one has none,
        another force law's structure, or a law the compiled functions do not take)."""
        if machine is None:
            return np.concatenate([self.chart.geometry, self._tree.values(self.model), self.law.constants()])
        if not compiles(machine):
            return None
        law = LegForceLaw(machine)
        if law.structure != self.law.structure:
            return None
        layout = MachineLayout.from_machine(machine)
        model = self.machine_model.tree_model(machine, layout, frames=False)
        tree = None if model is None else self._tree.values(model)
        if tree is None:
            return None
        return np.concatenate([PoseChart.geometry_of(layout), tree, law.constants()])

    @staticmethod
    def reference_poses(values: np.ndarray) -> np.ndarray:
        """The reference pose (0, H0, 0) of each row of :meth:`machine_values`, shape (n, 3)."""
        values = np.atleast_2d(values)
        return np.column_stack([np.zeros(len(values)), values[:, 0], np.zeros(len(values))])

    def with_geometry(self, machine: Machine) -> "ReducedMachineDynamics":
        """The dynamics of ``machine``, another geometry of this kinematic tree, its model updated
        from this one's (:meth:`MachineModel.with_geometry`) rather than built from URDF text."""
        return ReducedMachineDynamics(machine, self.machine_model.with_geometry(machine))

    def evaluate(
        self, pose: np.ndarray, rate: np.ndarray, t: float, p: np.ndarray, auxiliary=None, *, sinusoid: bool = True
    ) -> ReducedDerivatives:
        """Platform accelerations and Jacobians at (pose, rate, t, p[, w]).

        With ``sinusoid=False`` the actuators push with their mean force F0 only.
        """
        auxiliary = None if auxiliary is None else np.reshape(auxiliary, (1, -1))
        return self.evaluate_samples(
            np.reshape(pose, (1, 3)), np.reshape(rate, (1, 3)), np.array([t]), p, auxiliary, sinusoid=sinusoid
        ).sample(0)

    def at_reference_pose(self, parameters: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """ÿ and ∂ÿ/∂y at rest at the reference pose under the mean drive force, for designs p (n, 5).

        Every stroke is zero there, where a gas spring charged for the design's k pushes with 0 and
        stiffens with that k, a leg with its own charge pushes with its fixed preload (0 unless its
        rod_pressure is set) and a chamber at rest pushes with F0, so both are affine in F0 and k
        (and free of Δφ, c and ω at rest): three evaluations, made with the model, give them for
        any design.
        Shapes (n, 3), (n, 3, 3).
        """
        parameters = np.atleast_2d(parameters)
        force, stiffness = parameters[:, 0], parameters[:, 2]
        return tuple(
            constant + np.multiply.outer(force, per_force) + np.multiply.outer(stiffness, per_stiffness)
            for constant, per_force, per_stiffness in self._reference_basis
        )

    def _rest_at_reference_basis(self) -> list:
        """(constant, per N of F0, per N/m of k) of ÿ and of ∂ÿ/∂y, at rest at the reference pose
        (where a gas spring's charge need not be reachable: see :meth:`at_reference_pose`)."""
        basis = np.tile(nominal_vector(self.machine), (3, 1))
        basis[:, 0], basis[:, 2] = [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]  # p = 0, then F0 = 1 N, then k = 1 N/m
        r = self.evaluate_samples(np.tile(self.reference_pose, (3, 1)), np.zeros((3, 3)), np.zeros(3), basis, sinusoid=False, checked=False)
        return [(value[0], value[1] - value[0], value[2] - value[0]) for value in (r.acceleration, r.d_pose)]

    def evaluate_samples(
        self,
        poses: np.ndarray,
        rates: np.ndarray,
        times: np.ndarray,
        p: np.ndarray,
        auxiliary=None,
        *,
        sinusoid: bool = True,
        checked: bool = True,
    ) -> ReducedDerivatives:
        """:meth:`evaluate` at m samples at once: poses and rates (m, 3), times (m,), auxiliary states (m, a).

        ``p`` is one design, shape (5,), or one per sample, shape (m, 5). Auxiliary states left out
        are the chambers' pressures at rest (:meth:`LegForceLaw.rest_auxiliary`). Every attribute of
        the result gains a leading axis of length m.
        """
        m = len(poses)
        self.evaluations += m
        p = np.asarray(p, dtype=float)
        law = self.law
        if auxiliary is None:
            auxiliary = np.broadcast_to(law.rest_auxiliary(p), (m, law.auxiliary_size))
        chart = self.chart.samples(poses, rates)
        tangent, velocity = chart.tangent, chart.velocity
        slides = self.slide_v
        strokes, stroke_rates = chart.configuration[:, self.slide_q], velocity[:, slides]
        times = np.asarray(times, dtype=float)
        legs = law.evaluate(strokes, stroke_rates, times, p, auxiliary, sinusoid=sinusoid, checked=checked)
        tau = np.zeros((m, self.nv))
        tau[:, slides] = legs.values
        # projected inverse dynamics
        mass = np.empty((m, self.nv, self.nv))
        bias_force = np.empty((m, self.nv))
        for j in range(m):
            mass[j] = pin.crba(self.model, self.data, chart.configuration[j])
            bias_force[j] = pin.rnea(self.model, self.data, chart.configuration[j], velocity[j], chart.bias[j])
        tangent_t = tangent.transpose(0, 2, 1)
        reduced_mass = tangent_t @ mass @ tangent
        inverse = np.linalg.inv(reduced_mass)
        to_reduced = inverse @ tangent_t  # ∂ÿ/∂τ, (m, 3, nv)
        acceleration = np.einsum("mij,mj->mi", to_reduced, tau - bias_force)
        joint_acceleration = np.einsum("mjk,mk->mj", tangent, acceleration)
        closure_force = bias_force + np.einsum("mjk,mk->mj", mass, joint_acceleration) - tau
        d_q = np.empty((m, self.nv, self.nv))
        d_v = np.empty((m, self.nv, self.nv))
        for j in range(m):
            d_q[j], d_v[j], _ = pin.computeRNEADerivatives(
                self.model, self.data, chart.configuration[j], velocity[j], joint_acceleration[j] + chart.bias[j]
            )
        d_q[:, slides, slides] -= legs.d_stroke  # − ∂τ/∂q
        d_v[:, slides, slides] -= legs.d_rate  # − ∂τ/∂v
        d_tangent = chart.tangent_derivative
        d_pose = -inverse @ (
            np.einsum("mjik,mj->mik", d_tangent, closure_force)
            + tangent_t
            @ (
                d_q @ tangent
                + d_v @ chart.velocity_derivative
                + mass @ (np.einsum("mjik,mi->mjk", d_tangent, acceleration) + chart.bias_pose)
            )
        )
        d_rate = -to_reduced @ (d_v @ tangent + mass @ chart.bias_rate)
        to_slides = to_reduced[:, :, slides]  # ∂ÿ/∂(slide forces), (m, 3, n_legs)
        extra = law.evaluate_auxiliary(strokes, stroke_rates, times, p, auxiliary, sinusoid=sinusoid)
        d_strokes, d_stroke_rates = tangent[:, slides], chart.velocity_derivative[:, slides]  # by pose; ∂ṡ/∂ẏ = d_strokes
        return ReducedDerivatives(
            acceleration=acceleration,
            d_pose=d_pose,
            d_rate=d_rate,
            d_time=np.einsum("mij,mj->mi", to_slides, legs.d_time),
            d_parameters=to_slides @ legs.d_parameters,
            d_auxiliary=to_slides @ legs.d_auxiliary,
            d_wave=to_slides @ legs.d_wave,
            auxiliary_rate=extra.values,
            auxiliary_d_pose=extra.d_stroke @ d_strokes + extra.d_rate @ d_stroke_rates,
            auxiliary_d_rate=extra.d_rate @ d_strokes,
            auxiliary_d_time=extra.d_time,
            auxiliary_d_parameters=extra.d_parameters,
            auxiliary_d_auxiliary=extra.d_auxiliary,
            auxiliary_d_wave=extra.d_wave,
            strokes=strokes,
            d_strokes=d_strokes,
            tangent=tangent,
            d_tau=to_reduced,
            reduced_mass=reduced_mass,
            configuration=chart.configuration,
        )
