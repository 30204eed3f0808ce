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

Coordinates: the pose (x, z, tilt) of the platform's CM in the world x–z
plane, z up, tilt about −y as the URDF's (positive lifts the +x end).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Optional

import numpy as np

from pneuvib.exceptions import InvalidParameterError, UnreachablePoseError
from pneuvib.machine.design_parameters import nominal_vector
from pneuvib.machine.parameters import Machine
from pneuvib.pneumatics.gas_spring import GasSpring

BAR = 1e5  # [Pa]: the solve's unit of pressure
BALANCE_TOLERANCE = 1e-9  # largest imbalance of a held pose [m/s²]


@dataclass(frozen=True)
class PoseCharge:
    """The supports' charges for a pose and what each leg does there.

    Attributes:
        pose: (x, z, tilt) of the platform's CM [m, m, rad], world x–z plane, z up.
        legs: Leg name → {"cap_pressure", "rod_pressure" [Pa abs, the charges at the reference
            pose], "force" [N, the spring's along the leg at the pose, lengthening positive,
            without the drive], "stiffness" [N/m, small-signal at the reference pose], "stroke" [m]}.
        adjusted: The legs whose charge was solved for (the supports).
        overrides: The dotted machine keys that give a machine these charges.
        residual: The platform's acceleration at rest at the pose with these charges (ẍ, z̈, γ̈).
        mean_pose: With :func:`charge_for_operating_tilt`, the mean pose (x, z, tilt) over the
            periodic steady state, whose tilt is the one asked for; else None.
    """

    pose: tuple
    legs: dict
    adjusted: tuple
    overrides: dict
    residual: tuple
    mean_pose: Optional[tuple] = None

    def as_dict(self) -> dict:
        """``{"pose": {"x", "z", "tilt"}, "legs": {...}, "adjusted", "residual"[, "mean_pose"]}``, SI units, radians."""
        x, z, tilt = self.pose
        data = {"pose": {"x": x, "z": z, "tilt": tilt}, "legs": self.legs, "adjusted": list(self.adjusted), "residual": list(self.residual)}
        if self.mean_pose is not None:
            data["mean_pose"] = dict(zip(("x", "z", "tilt"), self.mean_pose))
        return data


def charge_for_pose(
    machine: Machine,
    tilt: float,
    x: Optional[float] = None,
    z: Optional[float] = None,
    rod_pressure: Optional[float] = None,
    *,
    iterations: int = 30,
) -> PoseCharge:
    """The supports' charges that hold the platform at rest at the tilt (and the x or z given).

    The unknowns are the supports' cap charges and the pose coordinates not given; the three
    equations ÿ = 0 at rest. Newton's method with minimum-norm steps (charges in bar,
    positions in mm) from the present charges and static pose picks, among the charges that
    hold the pose, one near the present charges. Supports in pairs that act along one line in
    the x–z plane (the reference machine's) give two independent forces, not four: with both
    x and z fixed as well as the tilt there are then more equations than forces, and the pose
    is reachable only by chance.

    Args:
        machine: The machine; its actuators' mean force F0 and its spring model are kept.
        tilt: The platform's tilt [rad] (positive lifts the +x end).
        x: CM x [m], or None to leave it free.
        z: CM height [m], or None to leave it free.
        rod_pressure: Every support's rod-side charge [Pa abs]; None keeps each one's present one.
        iterations: Newton iterations allowed.

    Raises:
        InvalidParameterError: A support fixes its own ``stiffness`` (charge it by pressure instead),
            or the rod pressure is out of the chambers' range.
        UnreachablePoseError: A stroke limit, a chamber's pressure range, or the equations left
            unsolved stop the pose (each named, with the imbalance left).
    """
    from pneuvib.dynamics.reduced_machine_dynamics import ReducedMachineDynamics
    from pneuvib.linear.linear_batch import LinearBatch

    supports = [i for i, leg in enumerate(machine.legs) if not leg.is_actuator]
    for i in supports:
        if machine.legs[i].stiffness is not None:
            leg = machine.legs[i]
            raise InvalidParameterError(
                f"legs.{leg.name}.stiffness",
                leg.stiffness,
                "no value on a support charged for a pose: give its charge_pressure instead, or none",
            )
    springs = [GasSpring.of_leg(machine, machine.legs[i]) for i in supports]
    low, high = springs[0].atmospheric_pressure, springs[0].max_pressure
    if rod_pressure is not None and not low <= rod_pressure <= high:
        raise InvalidParameterError("rod_pressure", rod_pressure, f"a pressure in [{low:.6g}, {high:.6g}] Pa absolute")
    rods = [spring.rod_side_pressure if rod_pressure is None else float(rod_pressure) for spring in springs]
    p = nominal_vector(machine)
    names = [machine.legs[i].name for i in supports]

    def charged(caps) -> Machine:
        return machine.with_overrides(
            {
                f"legs.{name}.{key}": float(value)
                for name, cap, rod in zip(names, caps, rods)
                for key, value in (("charge_pressure", cap), ("rod_pressure", rod))
            }
        )

    # ÿ and ∂ÿ/∂pose at a pose are affine in each support's cap charge (its force and force–stroke
    # slope are): the machine with every support at the lowest charge and, per support, the one
    # with that support at the highest, give them exactly for any charge, in range or not
    corners = [ReducedMachineDynamics(charged([high if j == i else low for j in range(len(supports))])) for i in range(-1, len(supports))]
    present = LinearBatch(ReducedMachineDynamics(machine), p[None, :]).equilibrium[0]
    free = [axis for axis, given in ((0, x), (1, z)) if given is None]
    pose = np.array([present[0] if x is None else x, present[1] if z is None else z, tilt], dtype=float)
    caps = np.array([spring.charge_pressure for spring in springs])
    rows = np.array([1.0, 1.0, machine.platform.length / 2.0])  # γ̈ × half-length: every row in m/s²

    def rest(pose_, caps_):
        """(ÿ, ∂ÿ/∂p10 [per Pa], ∂ÿ/∂pose, strokes) at rest at pose_ with the supports charged to caps_."""
        at = [_at_rest(dynamics, pose_, p) for dynamics in corners]
        share = (caps_ - low) / (high - low)
        by_charge = np.column_stack([(a[0] - at[0][0]) / (high - low) for a in at[1:]])
        by_pose = at[0][1] + sum(t * (a[1] - at[0][1]) for t, a in zip(share, at[1:]))
        return at[0][0] + by_charge @ (caps_ - low), by_charge, by_pose, at[0][2]

    for iteration in range(iterations + 1):  # the last evaluation only checks the last step
        acceleration, by_charge, by_pose, strokes = rest(pose, caps)
        _check_strokes(machine, strokes, pose)
        if np.max(np.abs(rows * acceleration)) < BALANCE_TOLERANCE or iteration == iterations:
            break
        jacobian = rows[:, None] * np.hstack([by_charge * BAR, by_pose[:, free] * 1e-3])
        step = np.linalg.lstsq(jacobian, rows * acceleration, rcond=None)[0]
        caps = caps - step[: len(supports)] * BAR
        pose[free] -= step[len(supports) :] * 1e-3
    limits = [
        f"{name}'s cap charge would be {cap:.6g} Pa, beyond [{low:.6g}, {high:.6g}] Pa (atmospheric to pneumatics.max_pressure)"
        for name, cap in zip(names, caps)
        if not low <= cap <= high
    ]
    if limits:  # the charges balance it, but out of the chambers' range
        raise UnreachablePoseError(pose, limits)
    if np.max(np.abs(rows * acceleration)) > BALANCE_TOLERANCE:
        raise UnreachablePoseError(
            pose,
            [
                "the supports' forces cannot balance the platform at this pose"
                + (" (x and z are both fixed: free one of them)" if not free else "")
            ],
            acceleration,
        )
    zero = np.zeros((1, len(machine.legs)))
    result = charged(caps)
    dynamics = ReducedMachineDynamics(result)
    acceleration_at_pose, _, strokes_at_pose = _at_rest(dynamics, pose, p)
    law = dynamics.law
    springs_at_pose = law.forces(strokes_at_pose[None], zero, np.zeros(1), p, sinusoid=False)[0]
    springs_at_pose[law.actuators] -= law.amplitudes(p, 1)[0]  # the mean drive F0 is not the spring's
    stiffness = law.reference_stiffness(p)
    legs = {}
    for i, leg in enumerate(result.legs):
        spring = GasSpring.of_leg(result, leg)
        legs[leg.name] = {
            "cap_pressure": float(spring.charge_pressure),
            "rod_pressure": float(spring.rod_side_pressure),
            "force": float(springs_at_pose[i]),
            "stiffness": float(stiffness[i]),
            "stroke": float(strokes_at_pose[i]),
        }
    overrides = {
        f"legs.{name}.{key}": legs[name][field]
        for name in names
        for key, field in (("charge_pressure", "cap_pressure"), ("rod_pressure", "rod_pressure"))
    }
    return PoseCharge(tuple(float(v) for v in pose), legs, tuple(names), overrides, tuple(float(v) for v in acceleration_at_pose))


def _check_strokes(machine: Machine, strokes, pose) -> None:
    """Raises UnreachablePoseError when a leg's stroke at the pose is beyond its limits."""
    limits = machine.stroke_limits
    beyond = [
        f"{leg.name}'s stroke {s * 1e3:.4g} mm is beyond [{limits.shortest * 1e3:.4g}, {limits.longest * 1e3:.4g}] mm (stroke_limits)"
        for leg, s in zip(machine.legs, strokes)
        if not limits.shortest < s < limits.longest
    ]
    if beyond:
        raise UnreachablePoseError(pose, beyond)


def charge_for_operating_tilt(
    machine: Machine,
    tilt: float,
    x: Optional[float] = None,
    z: Optional[float] = None,
    rod_pressure: Optional[float] = None,
    *,
    tolerance: float = 1e-7,
    iterations: int = 10,
) -> PoseCharge:
    """:func:`charge_for_pose` for a mean tilt in operation: the platform's mean tilt over the
    periodic steady state (what ``simulate`` reports as ``mean.tilt``) is ``tilt``.

    Vibrating about a tilted pose shifts the mean tilt a little from the static one (the
    legs' geometry is nonlinear); the static tilt aimed at is corrected by that shift until
    the mean tilt is within ``tolerance`` [rad]. x and z, if given, are static values.

    Raises:
        As :func:`charge_for_pose`; PeriodicOrbitError: The orbit of a charged machine failed;
        UnreachablePoseError: Also when the correction does not settle.
    """
    from pneuvib.steady_state.methods import steady_state_of

    aim = float(tilt)
    for _ in range(iterations):
        charge = charge_for_pose(machine, aim, x, z, rod_pressure)
        mean = steady_state_of(machine.with_overrides(charge.overrides), "periodic").period.mean_pose
        if abs(mean[2] - tilt) <= tolerance:
            return dataclasses.replace(charge, mean_pose=tuple(float(v) for v in mean))
        aim -= float(mean[2]) - tilt
    raise UnreachablePoseError(
        charge.pose, [f"the mean tilt in operation settles no nearer than {abs(mean[2] - tilt):.3g} rad after {iterations} corrections"]
    )


def _at_rest(dynamics, pose: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(ÿ, ∂ÿ/∂pose, strokes) at rest at ``pose`` under the mean drive, from the compiled rest
    linearisation: ÿ = −M_r⁻¹ r, and ∂ÿ/∂pose = −M_r⁻¹ ∂r/∂pose (exact where r = 0, Newton's
    Jacobian elsewhere)."""
    values = dict(zip(dynamics.rest[1].name_out(), (np.asarray(v) for v in dynamics.rest[1](pose, p))))
    mass = values["reduced_mass"]
    return -np.linalg.solve(mass, values["residual"][:, 0]), -np.linalg.solve(mass, values["d_pose"]), values["strokes"][:, 0]
