"""The one force law of the legs: spring, damper and drive, vectorised over samples, with derivatives.

Along each leg, lengthening positive [N]:

    f = f_spring(s; k) − c ṡ + f_drive,

* **spring**: linear, −k s, with k the design's stiffness or the stiffness
  the leg's ``charge_pressure`` gives; or, with ``supports.model = "gas"``,
  the leg's polytropic gas spring (:mod:`pneuvib.pneumatics.gas_spring`),
  charged to give k (or to its own charge pressure). A spring rests at the
  reference pose (s = 0) unless its leg fixes its rod-side pressure
  (``rod_pressure``): then it pushes there with the gas spring's preload
  F(0), and the linear spring is F(0) − k s, its linearisation.
* **damper**: −c ṡ on every leg.
* **drive**, on the actuators: the ideal F0 (w + 1) with the drive wave
  w = sin(ωt − φ), φ = Δφ on the ``lag`` actuator and 0 on the ``lead``; or,
  with ``drive.model = "chamber"``, the force of a valve-fed cap chamber
  whose pressure is an auxiliary state and which tracks that ideal force
  (:mod:`pneuvib.pneumatics.chamber_drive`).

Every dynamics route takes its leg forces from here: the full chain's time
simulation, the reduced dynamics and through them the periodic orbit and the
linear model, and the MuJoCo cross-check's drive. Design parameters are
p = (F0, Δφ, k, c, ω) (:mod:`pneuvib.machine.design_parameters`), one design
for all samples (shape (5,)) or one per sample (shape (m, 5)). The numbers
serve the full chain's time simulation and the reports; the same law as CasADi
expressions (:meth:`LegForceLaw.symbolic_forces`) serves the compiled dynamics,
whose derivatives are CasADi's AD.
"""

from __future__ import annotations


import numpy as np

from pneuvib.machine.design_parameters import FORCE_AMPLITUDE, PHASE_OFFSET
from pneuvib.exceptions import HardwareLimitError
from pneuvib.machine.parameters import Machine
from pneuvib.pneumatics.chamber_drive import ChamberDrive
from pneuvib.pneumatics.gas_spring import GasSpring, charged_stiffnesses


GAS_CONSTANTS = (
    "cap_area",
    "rod_area",
    "reference_position",
    "cylinder_stroke",
    "dead_volume",
    "charge_slope",
    "charge_offset",
    "fixed_charge",
    "fixed_rod_charge",
)  # each gas spring's numbers in LegForceLaw.constants()


class LegForceLaw:
    """The leg forces of one machine, for any design p.

    Args:
        machine: The machine: its legs, spring and drive models and air data.

    Raises:
        HardwareLimitError: A leg's own charge pressure is out of range.
    """

    def __init__(self, machine: Machine):
        legs = machine.legs
        self.n_legs = len(legs)
        self.actuators = np.array([i for i, leg in enumerate(legs) if leg.is_actuator], dtype=int)
        acting = [legs[i] for i in self.actuators]
        # φ = Δφ · lag + own phase, F0 = design F0 · follows + own amplitude (an actuator's own values fix them)
        self.lag = np.array([1.0 if leg.actuator == "lag" and leg.phase is None else 0.0 for leg in acting])
        self.own_phase = np.array([0.0 if leg.phase is None else leg.phase for leg in acting])
        self.follows = np.array([1.0 if leg.force_amplitude is None else 0.0 for leg in acting])
        self.own_amplitude = np.array([0.0 if leg.force_amplitude is None else leg.force_amplitude for leg in acting])
        self.fixed_stiffness = charged_stiffnesses(machine)  # NaN where the leg takes the design's k
        self.free = np.isnan(self.fixed_stiffness)
        self.preload = np.array([0.0 if leg.rod_pressure is None else GasSpring.of_leg(machine, leg).preload for leg in legs])
        self.gas = None
        if machine.supports.model == "gas":
            self.gas = [
                GasSpring.of_leg(machine, leg, charge_pressure=leg.charge_pressure or machine.pneumatics.atmospheric_pressure)
                for leg in legs
            ]
            self._slopes = [spring.charge_pressure_slope() for spring in self.gas]
            self._fixed_charge = [
                leg.charge_pressure if leg.stiffness is None else spring.charge_pressure_for(leg.stiffness)
                for leg, spring in zip(legs, self.gas)
            ]
        self.chamber = ChamberDrive(machine) if machine.drive.model == "chamber" else None

    @property
    def auxiliary_size(self) -> int:
        """Number of auxiliary states (the chambers' pressures)."""
        return 0 if self.chamber is None else self.chamber.size

    # -- the pieces -------------------------------------------------------------------------

    @staticmethod
    def _columns(p, m: int):
        """p as five (m, 1) columns."""
        p = np.asarray(p, dtype=float)
        p = np.broadcast_to(p, (m, 5)) if p.ndim == 1 else p
        return [p[:, i : i + 1] for i in range(5)]

    def amplitudes(self, p, m: int) -> np.ndarray:
        """Each actuator's F0 [N], shape (m, n_a): the design's, or its own."""
        return self._columns(p, m)[0] * self.follows + self.own_amplitude

    def phases(self, times, p, m: int) -> np.ndarray:
        """The actuators' drive phases ωt − φ [rad], shape (m, n_a)."""
        _, phase_offset, _, _, omega = self._columns(p, m)
        return omega * np.asarray(times, dtype=float).reshape(m, 1) - phase_offset * self.lag - self.own_phase

    def ideal_drive(self, times, p, *, sinusoid: bool = True) -> np.ndarray:
        """F0 (sin(ωt − φ) + 1) of each actuator [N], shape (m, n_a); F0 alone with ``sinusoid=False``."""
        m = len(np.atleast_1d(times))
        wave = np.sin(self.phases(times, p, m)) if sinusoid else 0.0
        return self.amplitudes(p, m) * (wave + 1.0)

    def charge_pressures(self, p, m: int) -> list:
        """Each gas spring's cap-side charge p10 [Pa abs] for the designs, as (m, 1) columns (a leg
        with its own charge is checked when the law is built).

        Raises:
            HardwareLimitError: A design's stiffness needs a charge outside the cylinder's range.
        """
        stiffness = self._columns(p, m)[2]
        pressures = []
        for spring, (slope, offset), fixed in zip(self.gas, self._slopes, self._fixed_charge):
            if fixed is not None:
                pressures.append(np.full((m, 1), fixed))
                continue
            pressure = (stiffness - offset) / slope
            low, high = spring.pressure_range
            bad = (pressure < low) | (pressure > high)
            if np.any(bad):
                value = float(stiffness[np.argmax(bad), 0])
                raise HardwareLimitError.pressure(spring.leg, "stiffness", value, (slope * low + offset, slope * high + offset), "N/m")
            pressures.append(pressure)
        return pressures

    def _springs(self, strokes, p, m: int) -> np.ndarray:
        """Spring forces (m, n) [N]."""
        if self.gas is None:
            stiffness = np.where(self.free, self._columns(p, m)[2], self.fixed_stiffness)
            return self.preload - stiffness * strokes
        pressures = self.charge_pressures(p, m)
        return np.hstack([spring.force(strokes[:, i : i + 1], p10) for i, (spring, p10) in enumerate(zip(self.gas, pressures))])

    def reference_stiffness(self, p) -> np.ndarray:
        """Each leg's small-signal spring stiffness at the reference pose [N/m], shape (n,): the
        design's k, or the leg's own where its charge pressure fixes it (linear and gas springs alike)."""
        return np.where(self.free, float(np.asarray(p, dtype=float)[2]), self.fixed_stiffness)

    # -- forces -------------------------------------------------------------------------------

    def forces(self, strokes, rates, times, p, auxiliary=None, *, sinusoid: bool = True) -> np.ndarray:
        """Along each leg [N], shape (m, n), from strokes and stroke rates (m, n) [m, m/s], times (m,) [s],
        designs p and the chamber pressures (m, a) [Pa abs], if any."""
        strokes, rates = np.atleast_2d(strokes), np.atleast_2d(rates)
        m = len(strokes)
        damping = self._columns(p, m)[3]
        total = self._springs(strokes, p, m) - damping * rates
        if self.chamber is None:
            total[:, self.actuators] += self.ideal_drive(times, p, sinusoid=sinusoid)
        else:
            total[:, self.actuators] += self.chamber.forces(np.atleast_2d(auxiliary))
        return total

    @property
    def structure(self) -> tuple:
        """What the compiled forces fix of this law, hashable: the legs, the actuators, which legs
        take the design's k, which actuators follow the design's F0 and which lag by its Δφ, and
        with gas springs which legs' cap charges follow k and which rod sides follow their cap.
        Laws of one structure share a compiled expression, with :meth:`constants` as its input."""
        gas = None
        if self.gas is not None:
            gas = (tuple(fixed is None for fixed in self._fixed_charge), tuple(spring.rod_charge is None for spring in self.gas))
        return (self.n_legs, tuple(self.actuators), tuple(self.free), tuple(self.follows), tuple(self.lag), gas, self.chamber is not None)

    def constants(self) -> np.ndarray:
        """The law's own numbers, as :meth:`symbolic_forces` takes them: each leg's preload [N],
        the fixed stiffness of each leg not taking the design's k [N/m], each actuator's own F0 [N]
        and its own phase [rad]; with gas springs then, leg by leg, ``GAS_CONSTANTS``
        (A1 [m²], A2 [m²], x0 [m], L [m], the dead volume [m³], the charge's slope [N/m per Pa]
        and offset [N/m] in k = slope p10 + offset, a fixed cap charge p10 [Pa abs] and a fixed
        rod charge p20 [Pa abs], 0 where they follow), and the polytropic index n and the
        atmospheric pressure [Pa]; with the chamber drive last, its own numbers
        (:meth:`~pneuvib.pneumatics.chamber_drive.ChamberDrive.constants`)."""
        parts = [self.preload, self.fixed_stiffness[~self.free], self.own_amplitude, self.own_phase]
        if self.gas is not None:
            for spring, (slope, offset), fixed in zip(self.gas, self._slopes, self._fixed_charge):
                parts.append(
                    [
                        spring.cap_area,
                        spring.rod_area,
                        spring.reference_position,
                        spring.cylinder_stroke,
                        spring.dead_volume,
                        slope,
                        offset,
                        0.0 if fixed is None else fixed,
                        0.0 if spring.rod_charge is None else spring.rod_charge,
                    ]
                )
            parts.append([self.gas[0].polytropic_index, self.gas[0].atmospheric_pressure])
        if self.chamber is not None:
            parts.append(self.chamber.constants())
        return np.concatenate([np.asarray(part, dtype=float) for part in parts])

    def symbolic_forces(self, strokes, rates, p, waves, constants=None, pressures=None):
        """:meth:`forces` as CasADi expressions, for the compiled reduced dynamics: strokes and stroke
        rates (n,) [m, m/s] and p (5,) symbols or numbers, the actuators' drive waves (n_a,),
        sin(ωt − φ) with φ from :meth:`symbolic_lags` (0 for the mean force alone), and with the
        chamber drive the chambers' pressures (n_a,) [Pa abs]; every spring and drive model (gas
        springs as :class:`~pneuvib.pneumatics.gas_spring.GasSpring`'s polytropic chambers).
        ``constants`` (a symbol shaped as :meth:`constants`) replace this law's own numbers, so that
        one expression serves every law of its :attr:`structure`. The expressions check no range: a
        gas spring's charge for k and its piston's travel are checked where the numbers are
        (:meth:`charge_pressures`, the strokes along a solution)."""
        import casadi

        _, _, stiffness, damping, _ = (p[i] for i in range(5))
        values = self.constants().tolist() if constants is None else constants
        preload, fixed, _, _ = self._constant_parts(values)
        forces, fixed = [], iter(fixed)
        gas = self._gas_forces(strokes, stiffness, values) if self.gas is not None else None
        for i in range(self.n_legs):
            if gas is not None:
                forces.append(gas[i] - damping * rates[i])
                continue
            spring = stiffness if self.free[i] else next(fixed)
            forces.append(preload[i] - spring * strokes[i] - damping * rates[i])
        if self.chamber is None:
            drive = self.symbolic_ideal_drive(p, waves, values)
        else:
            area, shared = self._chamber_parts(values)
            drive = [(pressures[j] - shared[0]) * area[j] for j in range(len(self.actuators))]
        for j, i in enumerate(self.actuators):
            forces[i] = forces[i] + drive[j]
        return casadi.vertcat(*forces)

    def symbolic_ideal_drive(self, p, waves, constants=None) -> list:
        """F0 (w + 1) of each actuator [N] as expressions of p and its drive wave w (:meth:`ideal_drive`)."""
        own_amplitude = self._constant_parts(self.constants().tolist() if constants is None else constants)[2]
        return [(p[FORCE_AMPLITUDE] * float(self.follows[j]) + own_amplitude[j]) * (waves[j] + 1.0) for j in range(len(self.actuators))]

    def symbolic_auxiliary_rates(self, strokes, rates, p, waves, pressures, constants=None):
        """:meth:`auxiliary_rates` as CasADi expressions (arguments as for :meth:`symbolic_forces`):
        the chambers' ṗ [Pa/s] (n_a,), empty without the chamber drive."""
        import casadi

        if self.chamber is None:
            return casadi.SX(0, 1)
        values = self.constants().tolist() if constants is None else constants
        ideal = casadi.vertcat(*self.symbolic_ideal_drive(p, waves, values))
        act = [int(i) for i in self.actuators]
        own = None if constants is None else values[len(values) - len(self.chamber.constants()) :]
        return self.chamber.pressure_rates(
            ideal, pressures, casadi.vertcat(*(strokes[i] for i in act)), casadi.vertcat(*(rates[i] for i in act)), own
        )

    def symbolic_rest_auxiliary(self, p, constants=None):
        """:meth:`rest_auxiliary` as CasADi expressions: each chamber at the pressure of the mean force (valves shut)."""
        import casadi

        if self.chamber is None:
            return casadi.SX(0, 1)
        values = self.constants().tolist() if constants is None else constants
        area, shared = self._chamber_parts(values)
        mean = self.symbolic_ideal_drive(p, [0.0] * len(self.actuators), values)
        return casadi.vertcat(*(shared[0] + force / a for force, a in zip(mean, area)))

    def _chamber_parts(self, constants) -> tuple:
        """The chamber drive's areas and shared numbers within :meth:`constants` (numbers or a symbol)."""
        size = len(self.chamber.constants())
        start = len(constants) - size
        return [constants[start + j] for j in range(self.chamber.size)], [
            constants[start + self.chamber.size + i] for i in range(size - self.chamber.size)
        ]

    def symbolic_lags(self, p, constants=None) -> list:
        """:meth:`lags` as CasADi expressions of p (and ``constants``, as for :meth:`symbolic_forces`)."""
        own_phase = self._constant_parts(self.constants().tolist() if constants is None else constants)[3]
        return [p[PHASE_OFFSET] * float(self.lag[j]) + own_phase[j] for j in range(len(self.actuators))]

    def _gas_forces(self, strokes, stiffness, constants) -> list:
        """Each gas spring's force [N] as expressions of its stroke and the design's k (see
        :meth:`GasSpring.force`): p1 = p10 (V10/V1)^n, p2 = p20 (V20/V2)^n with V1 = A1 (x0 + s) + V0,
        V2 = A2 (L − x0 − s) + V0; p10 from k where it follows it, p20 balancing the cylinder at the
        reference pose where it follows p10; F = p1 A1 − p2 A2 − p_atm (A1 − A2)."""
        start = len(constants) - len(self.gas) * len(GAS_CONSTANTS) - 2 - (0 if self.chamber is None else len(self.chamber.constants()))
        n, atmospheric = constants[start + len(self.gas) * len(GAS_CONSTANTS)], constants[start + len(self.gas) * len(GAS_CONSTANTS) + 1]
        follows_k, rod_follows = self.structure[5]
        forces = []
        for i in range(self.n_legs):
            a1, a2, x0, length, dead, slope, offset, p10, p20 = (
                constants[start + len(GAS_CONSTANTS) * i + j] for j in range(len(GAS_CONSTANTS))
            )
            if follows_k[i]:
                p10 = (stiffness - offset) / slope
            if rod_follows[i]:
                p20 = (p10 * a1 - atmospheric * (a1 - a2)) / a2
            v10, v20 = a1 * x0 + dead, a2 * (length - x0) + dead
            v1, v2 = a1 * (x0 + strokes[i]) + dead, a2 * (length - x0 - strokes[i]) + dead
            forces.append(p10 * (v10 / v1) ** n * a1 - p20 * (v20 / v2) ** n * a2 - atmospheric * (a1 - a2))
        return forces

    def _constant_parts(self, constants) -> tuple:
        """:meth:`constants` (numbers or a symbol) split into (preload, fixed stiffness, own F0, own phase)."""
        n, fixed, a = self.n_legs, int(np.sum(~self.free)), len(self.actuators)
        ends = np.cumsum([n, fixed, a, a])
        return tuple([constants[i] for i in range(start, end)] for start, end in zip(np.r_[0, ends[:-1]], ends))

    # -- auxiliary states (chamber pressures) ---------------------------------------------------

    def initial_auxiliary(self, p) -> np.ndarray:
        """The auxiliary states at t = 0: the chambers at the pressures of the ideal drive, shape (a,)."""
        if self.chamber is None:
            return np.zeros(0)
        return self.chamber.initial_pressures(self.ideal_drive(np.zeros(1), p))[0]

    def rest_auxiliary(self, p) -> np.ndarray:
        """The auxiliary states at rest under the mean drive F0 (valves shut): shape (a,) for one
        design p (5,), (m, a) for designs p (m, 5)."""
        p = np.asarray(p, dtype=float)
        m = 1 if p.ndim == 1 else len(p)
        if self.chamber is None:
            rest = np.zeros((m, 0))
        else:
            rest = self.chamber.reference_pressure(self.ideal_drive(np.zeros(m), p, sinusoid=False))
        return rest[0] if p.ndim == 1 else rest

    def auxiliary_rates(self, strokes, rates, times, p, auxiliary, *, sinusoid: bool = True) -> np.ndarray:
        """The chambers' ṗ [Pa/s], shape (m, a) (shape (m, 0) without chambers)."""
        strokes = np.atleast_2d(strokes)
        if self.chamber is None:
            return np.zeros((len(strokes), 0))
        act = self.actuators
        return self.chamber.pressure_rates(
            self.ideal_drive(times, p, sinusoid=sinusoid), np.atleast_2d(auxiliary), strokes[:, act], np.atleast_2d(rates)[:, act]
        )

    # -- energy ---------------------------------------------------------------------------------

    def spring_energy(self, strokes, p) -> float:
        """Elastic energy stored in the springs from the reference pose [J], for one sample of strokes (n,):
        −∫₀ˢ f_spring ds, so a preloaded spring's is negative where it has lengthened."""
        strokes = np.asarray(strokes, dtype=float)
        if self.gas is None:
            return float(np.sum(0.5 * self.reference_stiffness(p) * strokes**2 - self.preload * strokes))
        pressures = self.charge_pressures(p, 1)
        return float(sum(spring.charged(float(p10[0, 0])).energy(s) for spring, p10, s in zip(self.gas, pressures, strokes)))
