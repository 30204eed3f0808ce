"""The machine linearised about its loaded static equilibrium: modes and the first-harmonic response.

The platform's pose y, in the chart's n coordinates ((x, z, γ) planar, in the world x–z plane,
z up; (x, y, z, r) spatial), is the machine's independent coordinate set; the legs follow in
closed form. About the static equilibrium y0 under gravity and the mean actuator force F0, the
exact derivatives of the compiled reduced dynamics (whatever the spring and drive models:
:mod:`pneuvib.forces`) give, with the reduced mass M,

    M δÿ + K δy + C δẏ + R_w δw = Re(F e^{iωt}),
    δẇ = B_y δy + B_ẏ δẏ + B_w δw + Re(g e^{iωt}),

with w the chambers' pressures when the drive is valve-fed (none otherwise)
(:class:`~pneuvib.linear.linear_batch.LinearBatch`, which this model is one design of). Gas
springs enter through their stiffness at the equilibrium's strokes. The chamber drive enters
through its pressures: at the equilibrium the valves are shut (each chamber holds the pressure
of the mean force), the drive's first harmonic g moves each chamber's reference pressure, and
the valve's different filling and venting gains are averaged (the first harmonic of that
asymmetric gain for small signals: :mod:`pneuvib.pneumatics.chamber_drive`). K includes the
geometric stiffness of the preloaded, inclined legs. Without chambers the steady state is
y = y0 + Re(Y e^{iωt}) with (K − ω²M + iωC) Y = F; with them, (iω I − A) X = (0, M⁻¹F, g) over
the state X = (δy, δẏ, δw). The undamped modes solve the symmetric generalised problem
K φ = ω² M φ (mass-normalised φ, φᵀ M φ = 1), with the modal damping estimate φᵀ C φ / (2ω)
(exact for proportional damping only). The damped modes are the eigenvalues λ of the state
matrix A: a complex pair is an oscillating mode with natural frequency |λ|, damped frequency
|Im λ| and damping ratio −Re λ / |λ|; a real λ is an overdamped motion that decays as e^{λt}.
"""

from __future__ import annotations

import math
import time as clock
from dataclasses import dataclass

import numpy as np

from pneuvib.dynamics.reduced_machine_dynamics import ReducedMachineDynamics
from pneuvib.ellipse.ellipse import Ellipse
from pneuvib.exceptions import HardwareLimitError
from pneuvib.linear.linear_batch import GROWTH_TOLERANCE, LinearBatch
from pneuvib.machine.design_parameters import OMEGA, nominal_vector
from pneuvib.machine.parameters import Machine


@dataclass(frozen=True)
class DampedMode:
    """One eigenvalue (or conjugate pair) of the damped linear machine's state-space matrix.

    Attributes:
        eigenvalue: λ [1/s]; for a pair, the one with Im λ > 0.
        oscillating: True for a complex pair, False for a real, overdamped λ.
        natural_frequency: |λ| / 2π [Hz].
        damped_frequency: |Im λ| / 2π [Hz] (0 when overdamped).
        damping_ratio: −Re λ / |λ| [-] (1 for a real λ, which does not oscillate).
        decay_time: 1 / (−Re λ), the time the motion takes to fall by e [s]; inf for a mode that
            does not decay (see ``growing``).
        shape: The pose part of the eigenvector over the platform's coordinates, complex, largest
            entry 1, shape (n,).
    """

    eigenvalue: complex
    oscillating: bool
    natural_frequency: float
    damped_frequency: float
    damping_ratio: float
    decay_time: float
    shape: np.ndarray

    @property
    def growing(self) -> bool:
        """Re λ > 0: the motion grows as e^{Re λ t}, about an unstable equilibrium."""
        return self.eigenvalue.real > GROWTH_TOLERANCE * max(1.0, abs(self.eigenvalue))

    @property
    def growth_rate(self) -> float:
        """Re λ [1/s]: positive for a growing mode, negative for a decaying one."""
        return float(self.eigenvalue.real)


@dataclass(frozen=True)
class Modes:
    """Natural vibration of the linearised machine.

    Attributes:
        frequencies: Undamped natural frequencies [Hz], ascending, shape (n,) (n = 3 planar, 6
            spatial); NaN for a mode of negative stiffness (ω² < 0: an unstable equilibrium, see
            ``growing``), 0 for a direction the layout leaves free.
        shapes: Undamped mode shapes, mass-normalised (φᵀ M φ = 1 with the reduced mass M over the
            platform's coordinates: (x, z, γ) planar, (x, y, z, rotation vector) spatial), one column
            per mode, shape (n, n).
        damping_ratios: Modal damping estimates ζ_i = φᵢᵀ C φᵢ / (2 ωᵢ) of the undamped
            shapes [-]; exact for proportional damping only (see ``damped``).
        damped: The damped system's modes from its state-space eigenvalues, by natural frequency.
        drive_frequency: [Hz].
        regime: "pre-resonant", "post-resonant" or "between resonances" (by the undamped frequencies),
            or "unstable" when a mode has negative stiffness.
    """

    frequencies: np.ndarray
    shapes: np.ndarray
    damping_ratios: np.ndarray
    damped: tuple
    drive_frequency: float
    regime: str

    @property
    def overdamped(self) -> bool:
        """No damped mode oscillates: every state-space eigenvalue is real."""
        return not any(mode.oscillating for mode in self.damped)

    @property
    def growing(self) -> tuple:
        """The damped modes that grow (Re λ > 0), fastest first: empty about a stable equilibrium."""
        return growing_modes(self.damped)

    @property
    def stable(self) -> bool:
        """No damped mode grows: the equilibrium is stable."""
        return not self.growing


def growing_modes(damped: tuple) -> tuple:
    """The :class:`DampedMode` s among ``damped`` that grow, fastest first."""
    return tuple(sorted((mode for mode in damped if mode.growing), key=lambda mode: -mode.growth_rate))


def check_stable(damped: tuple, what: str = "steady state") -> None:
    """Refuse an unstable equilibrium, given its damped modes.

    Raises:
        HardwareLimitError: A damped mode grows, with the growth rates of all that do.
    """
    growing = growing_modes(damped)
    if growing:
        raise HardwareLimitError.unstable([mode.growth_rate for mode in growing], what)


@dataclass(frozen=True)
class LinearResponse:
    """The linear model's steady state.

    Attributes:
        ellipse: First-harmonic CM ellipse (world x–z plane).
        mean: Static equilibrium of the CM [m]: (x0, z0) planar, (x0, y0, z0) spatial.
        equilibrium: Equilibrium pose y0 in the platform's coordinates, shape (n,).
        amplitudes: Complex amplitudes Y of those coordinates, shape (n,).
        stroke_amplitudes: Each leg's first-harmonic stroke amplitude [m].
        mean_strokes: Each leg's stroke at the equilibrium [m].
        auxiliary_mean: The chambers' pressures at the equilibrium [Pa abs], shape (a,).
        auxiliary_amplitudes: Their complex first-harmonic amplitudes [Pa], shape (a,).
        wall_s: Wall time of the evaluation [s].
    """

    ellipse: Ellipse
    mean: np.ndarray
    equilibrium: np.ndarray
    amplitudes: np.ndarray
    stroke_amplitudes: np.ndarray
    mean_strokes: np.ndarray
    auxiliary_mean: np.ndarray
    auxiliary_amplitudes: np.ndarray
    wall_s: float


class LinearModel:
    """Linearisation of a machine about its loaded equilibrium (F0, Δφ, k, c, ω given by p): one
    design of a :class:`~pneuvib.linear.linear_batch.LinearBatch`.

    Args:
        machine: The machine, planar or spatial, with any spring and drive model.
        parameters: p = (F0, Δφ, k, c, ω); None takes the machine's.
        dynamics: The machine's reduced dynamics, to reuse across designs.
        batch: A batch this design belongs to, and ``index``, its row there (see :meth:`for_designs`).

    Attributes:
        equilibrium: The static pose y0, shape (n,).
        mass, stiffness, damping: M, K, C over the platform's coordinates, shape (n, n).
        drive_force: F, the drive's complex first-harmonic generalised force, shape (n,).
        mean_strokes, d_strokes: The legs' strokes at y0 [m] and ∂strokes/∂y, shapes (legs,), (legs, n).
        auxiliary_mean: The chambers' pressures at rest [Pa abs], shape (a,).
        wall_s: Wall time to build it [s] (its share of the batch's).
    """

    def __init__(
        self,
        machine: Machine,
        parameters: np.ndarray = None,
        *,
        dynamics: ReducedMachineDynamics = None,
        batch: LinearBatch = None,
        index: int = 0,
    ):
        start = clock.perf_counter()
        self.machine = machine
        self.dynamics = dynamics or (batch.dynamics if batch is not None else ReducedMachineDynamics.of(machine))
        self.parameters = nominal_vector(machine) if parameters is None else np.asarray(parameters, dtype=float)
        batch = batch or LinearBatch(self.dynamics, self.parameters[None, :])
        self.equilibrium = batch.equilibrium[index].copy()
        self.mass, self.stiffness, self.damping = batch.mass[index], batch.stiffness[index], batch.damping[index]
        self.drive_force = batch.drive_force[index]
        self.mean_strokes, self.d_strokes = batch.mean_strokes[index], batch.d_strokes[index]
        self.auxiliary_mean, self._auxiliary_amplitudes = batch.auxiliary_mean[index], batch.auxiliary_amplitudes[index]
        self._amplitudes, self._state = batch.amplitudes[index], batch.state_matrices()[index]
        self.wall_s = clock.perf_counter() - start

    @classmethod
    def for_designs(cls, machine: Machine, parameters: np.ndarray, *, dynamics: ReducedMachineDynamics = None) -> list["LinearModel"]:
        """Linear models of many designs p (rows of ``parameters``, shape (N, 5)) of the machine,
        solved together in one :class:`~pneuvib.linear.linear_batch.LinearBatch`."""
        start = clock.perf_counter()
        dynamics = dynamics or ReducedMachineDynamics.of(machine)
        parameters = np.atleast_2d(np.asarray(parameters, dtype=float))
        batch = LinearBatch(dynamics, parameters)
        shared = (clock.perf_counter() - start) / len(parameters)
        models = [cls(machine, p, batch=batch, index=k) for k, p in enumerate(parameters)]
        for model in models:
            model.wall_s += shared
        return models

    def state_matrix(self) -> np.ndarray:
        """The linearised state equation's matrix A over (δy, δẏ[, δw]), shape (2n + a, 2n + a)."""
        return self._state

    def response(self) -> LinearResponse:
        """The first-harmonic steady state and its ellipse (see the module's equations): about an
        unstable equilibrium (:meth:`modes`' ``stable``) the forced response is no steady state, and
        the steady-state routes (:mod:`pneuvib.steady_state.methods`) refuse it."""
        start = clock.perf_counter()
        amplitudes = self._amplitudes
        x_axis, _, z_axis = self.dynamics.chart.cm_axes
        ellipse = Ellipse.from_harmonics(
            abs(amplitudes[x_axis]), float(np.angle(amplitudes[x_axis])), abs(amplitudes[z_axis]), float(np.angle(amplitudes[z_axis]))
        )
        return LinearResponse(
            ellipse=ellipse,
            mean=self.equilibrium[[axis for axis in self.dynamics.chart.cm_axes if axis is not None]],
            equilibrium=self.equilibrium.copy(),
            amplitudes=amplitudes.copy(),
            stroke_amplitudes=np.abs(self.d_strokes @ amplitudes),
            mean_strokes=self.mean_strokes.copy(),
            auxiliary_mean=np.array(self.auxiliary_mean, copy=True),
            auxiliary_amplitudes=np.array(self._auxiliary_amplitudes, copy=True),
            wall_s=self.wall_s + clock.perf_counter() - start,
        )

    def modes(self) -> Modes:
        """Undamped modes (symmetric generalised eigenproblem) and damped modes (state space)."""
        return modal_analysis(self.mass, self.stiffness, self.damping, self.state_matrix(), self.parameters[OMEGA])

    def damped_modes(self) -> tuple:
        """The eigenvalues of the :meth:`state_matrix` (chamber pressures included) as
        :class:`DampedMode` s, by natural frequency."""
        return damped_modes(self.state_matrix(), len(self.mass))


def modal_analysis(mass: np.ndarray, stiffness: np.ndarray, damping: np.ndarray, state: np.ndarray, omega: float) -> Modes:
    """The :class:`Modes` of a linear machine in n coordinates (3 planar, 6 spatial).

    Args:
        mass: M, shape (n, n).
        stiffness: K, shape (n, n).
        damping: C, shape (n, n).
        state: The state matrix A over (δy, δẏ[, δw]) (see :meth:`LinearModel.state_matrix`).
        omega: The drive's ω [rad/s].
    """
    from scipy.linalg import eigh

    n = len(mass)
    symmetric_stiffness = 0.5 * (stiffness + stiffness.T)  # symmetric at a conservative equilibrium, to round-off
    squared, shapes = eigh(symmetric_stiffness, 0.5 * (mass + mass.T))  # ascending, φᵀ M φ = 1
    shapes = shapes * np.sign(shapes[np.argmax(np.abs(shapes), axis=0), np.arange(n)])  # largest entry positive
    with np.errstate(invalid="ignore", divide="ignore"):  # a negative ω² (an unstable equilibrium) gives a NaN frequency
        frequencies = np.sqrt(squared) / (2.0 * math.pi)
        ratios = np.einsum("ji,jk,ki->i", shapes, damping, shapes) / (2.0 * np.sqrt(squared))
    drive = omega / (2.0 * math.pi)
    if not np.all(np.isfinite(frequencies)):
        regime = "unstable"  # a mode of negative stiffness: no resonance to be before or after
    else:
        regime = "pre-resonant" if drive < frequencies[0] else "post-resonant" if drive > frequencies[-1] else "between resonances"
    return Modes(frequencies, shapes, ratios, damped_modes(state, n), drive, regime)


def damped_modes(state: np.ndarray, n: int) -> tuple:
    """The eigenvalues of a state matrix over (δy [n], δẏ [n], …) as :class:`DampedMode` s, by natural frequency."""
    eigenvalues, vectors = np.linalg.eig(state)
    modes = []
    for value, vector in zip(eigenvalues, vectors.T):
        if value.imag < -1e-9 * abs(value):
            continue  # the conjugate of a pair kept once
        oscillating = abs(value.imag) > 1e-9 * abs(value)
        shape = vector[:n] / vector[:n][np.argmax(np.abs(vector[:n]))]
        modes.append(
            DampedMode(
                eigenvalue=complex(value) if oscillating else complex(value.real, 0.0),
                oscillating=bool(oscillating),
                natural_frequency=float(abs(value) / (2.0 * math.pi)),
                damped_frequency=float(abs(value.imag) / (2.0 * math.pi)) if oscillating else 0.0,
                damping_ratio=float(-value.real / abs(value)) if abs(value) > 0 else 0.0,
                decay_time=float(-1.0 / value.real) if value.real < 0 else math.inf,
                shape=shape if oscillating else shape.real,
            )
        )
    return tuple(sorted(modes, key=lambda mode: mode.natural_frequency))


# The linear model's validated range (benchmarks/linear_accuracy.py): its ellipse error
# against the nonlinear periodic orbit grows with the square of the largest stroke
# amplitude, about 5e-6 per mm²: 1e-4 at 4.5 mm, 0.1 % near 14 mm (beyond the
# 12.5 mm strokes). Within 4.5 mm it is trusted to 0.01 %.
VALIDATED_STROKE_AMPLITUDE = 4.5e-3  # [m]


def within_validated_range(response: LinearResponse) -> bool:
    """The response's largest stroke amplitude is inside the validated range."""
    return bool(np.max(response.stroke_amplitudes) <= VALIDATED_STROKE_AMPLITUDE)


def linear_range(response: LinearResponse, machine: Machine) -> dict:
    """Where a linear response sits against the linear model's validated range and the cylinders.

    A response whose strokes pass the cylinders' range (``stroke_limits``) describes no motion
    the machine can make: the linear model extrapolates without bound (a 90 m amplitude at a
    huge force), so such a result is flagged, never passed off as the machine's.

    Returns:
        JSON-ready: ``largest_stroke_amplitude`` [m], ``validated_stroke_amplitude`` [m],
        ``within_validated_range``, ``stroke_range`` [m] (shortest, longest reached) and
        ``within_strokes`` (the range inside ``stroke_limits``).
    """
    limits = machine.stroke_limits
    shortest = float(np.min(response.mean_strokes - response.stroke_amplitudes))
    longest = float(np.max(response.mean_strokes + response.stroke_amplitudes))
    return {
        "largest_stroke_amplitude": float(np.max(response.stroke_amplitudes)),
        "validated_stroke_amplitude": VALIDATED_STROKE_AMPLITUDE,
        "within_validated_range": within_validated_range(response),
        "stroke_range": [shortest, longest],
        "within_strokes": bool(limits.shortest <= shortest and longest <= limits.longest),
    }
