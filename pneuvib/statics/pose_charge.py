"""Inverse statics: the supports' cap-side charges that hold the platform at a working pose.

The supports (the legs without an actuator) are charged on both sides. The
rule: each support's rod side keeps a given charge p20 (by default the one it
has now), and its cap side's p10 is the unknown, with the pose coordinates
not given. A leg's spring force at a fixed pose is affine in its own p10,
under either spring model (the gas spring's polytropic force, or the linear
spring F(0) − k s, whose F(0) and k are both affine in p10), and the
platform's acceleration at rest is affine in the leg forces. Holding the
pose, ÿ = 0 under gravity and the actuators' mean force F0, is solved by
Newton's method with minimum-norm steps from the present charges and static
pose, which picks a charge near the present one; a charge outside a chamber's
range [p_atm, p_atm + pneumatics.max_pressure] is refused, not clipped.

Poses, by the chart's keys (:attr:`~pneuvib.model.pose_chart.PoseChart.pose_keys`), world frame z
up: a planar machine's (x, z, tilt), the platform CM in the world x–z plane and its tilt about −y
as the URDF's (positive lifts the +x end), the tilt given; a spatial machine's (x, y, z, tilt_x,
tilt_y, tilt_z), its CM and the rotation vector of its attitude (right-handed about world x, y
and z: tilt_y is minus the planar tilt), tilt_x and tilt_y given.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Mapping, Optional

import numpy as np

from pneuvib.exceptions import ComputationError, InputError
from pneuvib.machine.design_parameters import nominal_vector
from pneuvib.pneumatics.gas_spring import GasSpring

BAR = 1e5  # [Pa]: the solve's unit of pressure
BALANCE_TOLERANCE = 1e-9  # largest imbalance of a held pose [m/s²]


@dataclass(frozen=True)
class PoseCharge:
    """The supports' charges for a pose and what each leg does there.

    Attributes:
        pose: The static pose by the chart's keys [m, rad] (see the module), world frame, z up.
        legs: Leg name → {"cap_pressure", "rod_pressure" [Pa abs, the charges at the reference
            pose], "force" [N, the spring's along the leg at the pose, lengthening positive,
            without the drive], "stiffness" [N/m, small-signal at the reference pose], "stroke" [m]}.
        adjusted: The legs whose charge was solved for (the supports).
        overrides: The dotted machine keys that give a machine these charges.
        residual: The platform's acceleration at rest at the pose with these charges, per
            coordinate [m/s², rad/s²].
        mean_pose: With :func:`charge_for_operating_tilt`, the mean pose over the periodic steady
            state by the same keys, whose tilts are the ones asked for; else None.
        tilt: The planar tilt of ``pose`` (about −y, positive lifting the +x end) [rad].
    """

    pose: dict
    legs: dict
    adjusted: tuple
    overrides: dict
    residual: tuple
    mean_pose: Optional[dict] = None
    tilt: float = 0.0

    def as_dict(self) -> dict:
        """``{"pose": {...}, "legs": {...}, "adjusted", "residual"[, "mean_pose"]}``, SI units, radians: a
        planar pose's keys x, z and tilt; a spatial one's x, y, z, tilt_x, tilt_y and tilt_z, with the
        planar ``tilt`` beside them."""
        data = {
            "pose": self._keyed(self.pose, self.tilt),
            "legs": self.legs,
            "adjusted": list(self.adjusted),
            "residual": list(self.residual),
        }
        if self.mean_pose is not None:
            data["mean_pose"] = self._keyed(self.mean_pose, None)
        return data

    @staticmethod
    def _keyed(pose: dict, tilt) -> dict:
        if "tilt" in pose or tilt is None:
            return dict(pose)
        return {**pose, "tilt": tilt}


def pose_keys(machine) -> tuple[tuple, tuple]:
    """(every key of a working pose, the keys it must give) for ``machine``'s chart (see the module)."""
    from pneuvib.model.mobility import chart_of, machine_model_of

    chart = chart_of(machine_model_of(machine))
    return chart.pose_keys, chart.level_keys


class PoseBalance:
    """The supports' charges that hold a machine's platform at rest at poses (see the module).

    ÿ and ∂ÿ/∂pose at a pose are affine in each support's cap charge (its force and force–stroke
    slope are): the machine with every support at the lowest charge and, per support, the one
    with that support at the highest give them exactly for any charge, in range or not. Those
    machines' rest Functions are built once here, for every pose solved.

    Args:
        machine: The machine; its actuators' mean force F0 and its spring model are kept.
        rod_pressure: Every support's rod-side charge [Pa abs]; None keeps each one's present one.

    Raises:
        InputError: A support fixes its own ``stiffness`` (charge it by pressure instead),
            or the rod pressure is out of the chambers' range.
    """

    def __init__(self, machine, rod_pressure: Optional[float] = None):
        from pneuvib.dynamics.reduced_machine_dynamics import ReducedMachineDynamics
        from pneuvib.linear.linear_batch import LinearBatch

        self.machine = machine
        self.supports = [i for i, leg in enumerate(machine.legs) if not leg.is_actuator]
        for i in self.supports:
            leg = machine.legs[i]
            if leg.stiffness is not None:
                raise InputError(
                    f"legs.{leg.name}.stiffness",
                    leg.stiffness,
                    "no value on a support charged for a pose: give its charge_pressure instead, or none",
                )
        springs = [GasSpring.of_leg(machine, machine.legs[i]) for i in self.supports]
        self.low, self.high = springs[0].atmospheric_pressure, springs[0].max_pressure
        if rod_pressure is not None and not self.low <= rod_pressure <= self.high:
            raise InputError("rod_pressure", rod_pressure, f"a pressure in [{self.low:.6g}, {self.high:.6g}] Pa absolute")
        self.rods = [spring.rod_side_pressure if rod_pressure is None else float(rod_pressure) for spring in springs]
        self.present_caps = np.array([spring.charge_pressure for spring in springs])
        self.names = [machine.legs[i].name for i in self.supports]
        self.p = nominal_vector(machine)
        count = len(self.supports)
        self.corners = [
            ReducedMachineDynamics(self.charged([self.high if j == i else self.low for j in range(count)])) for i in range(-1, count)
        ]
        chart = self.corners[0].chart
        self.keys, self.level_keys, self.tilt_axis = chart.pose_keys, chart.level_keys, chart.tilt_axis
        self.present = LinearBatch(ReducedMachineDynamics.of(machine), self.p[None, :]).equilibrium[0]
        self.rows = np.full(len(self.keys), machine.platform.length / 2.0)  # γ̈ × half-length: every row in m/s²
        self.rows[[axis for axis in chart.cm_axes if axis is not None]] = 1.0

    def charged(self, caps):
        """The machine with the supports' cap sides at ``caps`` [Pa abs] and their rod sides at the rod charges."""
        return self.machine.with_overrides(
            {
                f"legs.{name}.{key}": float(value)
                for name, cap, rod in zip(self.names, caps, self.rods)
                for key, value in (("charge_pressure", cap), ("rod_pressure", rod))
            }
        )

    def checked_pose(self, pose: Mapping[str, float]) -> dict:
        """``pose`` checked against the chart's keys.

        Raises:
            InputError: A key the chart has not, a tilt missing, or a value not finite.
        """
        for key, value in pose.items():
            if key not in self.keys:
                raise InputError(f"pose.{key}", value, f"a key among {', '.join(self.keys)} for this machine")
            if not math.isfinite(value):
                raise InputError(f"pose.{key}", value, "a finite number")
        missing = [key for key in self.level_keys if key not in pose]
        if missing:
            raise InputError("pose", dict(pose), f"a pose that gives {' and '.join(self.level_keys)} for this machine")
        return {key: float(value) for key, value in pose.items()}

    def solve(self, pose: Mapping[str, float], *, iterations: int = 30) -> PoseCharge:
        """The supports' charges that hold the platform at rest at ``pose`` (its keys given; the
        rest free).

        The unknowns are the supports' cap charges and the pose coordinates not given; the n
        equations ÿ = 0 at rest. Newton's method with minimum-norm steps (charges in bar,
        positions in mm, angles in mrad) from the present charges and static pose picks, among
        the charges that hold the pose, one near the present charges. Supports in pairs that act
        along one line in the x–z plane (the planar reference machine's) give two independent
        forces, not four: with both x and z fixed as well as the tilt there are then more
        equations than forces, and the pose is reachable only by chance.

        Raises:
            InputError: A key the chart has not, or a tilt missing.
            ComputationError: A stroke limit, a chamber's pressure range, or the equations left
                unsolved stop the pose (each named, with the imbalance left).
        """
        given = self.checked_pose(pose)
        free = [index for index, key in enumerate(self.keys) if key not in given]
        y = np.array([given.get(key, self.present[index]) for index, key in enumerate(self.keys)])
        caps = self.present_caps.copy()
        count = len(self.supports)
        for iteration in range(iterations + 1):  # the last evaluation only checks the last step
            acceleration, by_charge, by_pose, strokes = self._rest(y, caps)
            self._check_strokes(strokes, y)
            if np.max(np.abs(self.rows * acceleration)) < BALANCE_TOLERANCE or iteration == iterations:
                break
            jacobian = self.rows[:, None] * np.hstack([by_charge * BAR, by_pose[:, free] * 1e-3])
            step = np.linalg.lstsq(jacobian, self.rows * acceleration, rcond=None)[0]
            caps = caps - step[:count] * BAR
            y[free] -= step[count:] * 1e-3
        limits = [
            f"{name}'s cap charge would be {cap:.6g} Pa, beyond [{self.low:.6g}, {self.high:.6g}] Pa (atmospheric to pneumatics.max_pressure)"
            for name, cap in zip(self.names, caps)
            if not self.low <= cap <= self.high
        ]
        if limits:  # the charges balance it, but out of the chambers' range
            raise ComputationError.unreachable(self._named(y), limits)
        if np.max(np.abs(self.rows * acceleration)) > BALANCE_TOLERANCE:
            raise ComputationError.unreachable(
                self._named(y),
                [
                    "the supports' forces cannot balance the platform at this pose"
                    + ("" if free else f" (it fixes {', '.join(self.keys)}: free one of them)")
                ],
                acceleration,
            )
        return self._result(y, caps, acceleration, strokes)

    def _result(self, y, caps, acceleration, strokes) -> PoseCharge:
        from pneuvib.forces.leg_force_law import LegForceLaw

        result = self.charged(caps)
        law = LegForceLaw(result)
        zero = np.zeros((1, len(result.legs)))
        springs = law.forces(strokes[None], zero, np.zeros(1), self.p, sinusoid=False)[0]
        springs[law.actuators] -= law.amplitudes(self.p, 1)[0]  # the mean drive F0 is not the spring's
        stiffness = law.reference_stiffness(self.p)
        legs = {}
        for i, leg in enumerate(result.legs):
            spring = GasSpring.of_leg(result, leg)
            legs[leg.name] = {
                "cap_pressure": float(spring.charge_pressure),
                "rod_pressure": float(spring.rod_side_pressure),
                "force": float(springs[i]),
                "stiffness": float(stiffness[i]),
                "stroke": float(strokes[i]),
            }
        overrides = {
            f"legs.{name}.{key}": legs[name][field]
            for name in self.names
            for key, field in (("charge_pressure", "cap_pressure"), ("rod_pressure", "rod_pressure"))
        }
        return PoseCharge(self._named(y), legs, tuple(self.names), overrides, tuple(float(v) for v in acceleration), tilt=self.tilt_of(y))

    def tilt_of(self, y) -> float:
        """The planar tilt (about −y, positive lifting the +x end) of a pose in the chart's coordinates [rad]."""
        index, sign = self.tilt_axis
        return 0.0 if index is None else float(sign * y[index])  # a held tilt is none

    def _named(self, y) -> dict:
        return {key: float(value) for key, value in zip(self.keys, y)}

    def _rest(self, y, caps):
        """(ÿ, ∂ÿ/∂p10 [per Pa], ∂ÿ/∂pose, strokes) at rest at y with the supports charged to caps."""
        at = [_at_rest(dynamics, y, self.p) for dynamics in self.corners]
        span = self.high - self.low
        share = (caps - self.low) / span
        by_charge = np.column_stack([(a[0] - at[0][0]) / span for a in at[1:]])
        by_pose = at[0][1] + sum(t * (a[1] - at[0][1]) for t, a in zip(share, at[1:]))
        return at[0][0] + by_charge @ (caps - self.low), by_charge, by_pose, at[0][2]  # the strokes: the pose's alone

    def _check_strokes(self, strokes, y) -> None:
        """Raises ComputationError when a leg's stroke at the pose is beyond its limits."""
        limits = self.machine.stroke_limits
        beyond = [
            f"{leg.name}'s stroke {s * 1e3:.4g} mm is beyond [{limits.shortest * 1e3:.4g}, {limits.longest * 1e3:.4g}] mm (stroke_limits)"
            for leg, s in zip(self.machine.legs, strokes)
            if not limits.shortest < s < limits.longest
        ]
        if beyond:
            raise ComputationError.unreachable(self._named(y), beyond)


def charge_for_pose(machine, pose: Mapping[str, float], rod_pressure: Optional[float] = None, *, iterations: int = 30) -> PoseCharge:
    """The supports' charges that hold the platform at rest at ``pose`` (:meth:`PoseBalance.solve`).

    Args:
        machine: The machine, planar or spatial; its actuators' mean force F0 and its spring model are kept.
        pose: The pose's given coordinates by the chart's keys [m, rad] (see the module): a planar
            machine's tilt and optionally x and z; a spatial one's tilt_x and tilt_y and optionally
            x, y, z and tilt_z.
        rod_pressure: Every support's rod-side charge [Pa abs]; None keeps each one's present one.
        iterations: Newton iterations allowed.

    Raises:
        InputError: A key the chart has not or a tilt missing, a support that fixes its
            own ``stiffness`` (charge it by pressure instead), or the rod pressure out of range.
        ComputationError: A stroke limit, a chamber's pressure range, or the equations left
            unsolved stop the pose (each named, with the imbalance left).
    """
    return PoseBalance(machine, rod_pressure).solve(pose, iterations=iterations)


def charge_for_operating_tilt(
    machine,
    pose: Mapping[str, float],
    rod_pressure: Optional[float] = None,
    *,
    tolerance: float = 1e-7,
    iterations: int = 10,
) -> PoseCharge:
    """:func:`charge_for_pose` for tilts in operation: the platform's mean tilts over the periodic
    steady state (what ``simulate`` reports as ``mean.tilt``, or a spatial machine's mean rotation
    vector's x and y) are ``pose``'s.

    Vibrating about a tilted pose shifts the mean tilt a little from the static one (the legs'
    geometry is nonlinear); the static tilts aimed at are corrected by that shift until the mean
    tilts are within ``tolerance`` [rad]. The positions, if given, are static values.

    Raises:
        As :func:`charge_for_pose`; ComputationError: The orbit of a charged machine failed;
        ComputationError: Also when the correction does not settle.
    """
    from pneuvib.steady_state.methods import steady_state_of

    balance = PoseBalance(machine, rod_pressure)
    wanted = balance.checked_pose(pose)
    levels = [balance.keys.index(key) for key in balance.level_keys]
    aim = dict(wanted)
    for _ in range(iterations):
        charge = balance.solve(aim)
        mean = steady_state_of(machine.with_overrides(charge.overrides), "periodic").mean_pose
        shift = {balance.keys[index]: float(mean[index]) - wanted[balance.keys[index]] for index in levels}
        if max(abs(value) for value in shift.values()) <= tolerance:
            return dataclasses.replace(charge, mean_pose=dict(zip(balance.keys, (float(v) for v in mean))))
        for key, value in shift.items():
            aim[key] -= value
    raise ComputationError.unreachable(
        charge.pose,
        [f"the mean tilt in operation settles no nearer than {max(abs(v) for v in shift.values()):.3g} rad after {iterations} corrections"],
    )


def _at_rest(dynamics, pose: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(ÿ, ∂ÿ/∂pose, strokes) at rest at ``pose`` under the mean drive, from the compiled rest
    linearisation: ÿ = −M_r⁻¹ r, and ∂ÿ/∂pose = −M_r⁻¹ ∂r/∂pose (exact where r = 0, Newton's
    Jacobian elsewhere)."""
    values = dict(zip(dynamics.rest[1].name_out(), (np.asarray(v) for v in dynamics.rest[1](pose, p))))
    mass = values["reduced_mass"]
    return -np.linalg.solve(mass, values["residual"][:, 0]), -np.linalg.solve(mass, values["d_pose"]), values["strokes"][:, 0]
