"""Exact derivatives of the screening figures with respect to the deck's motion.

The kinetic model along the deck (:func:`pneuvib.deck.screening.march_function`) is one CasADi
Function of the feed rate, each deck point's |v| and landings, and the frequency, so its undersize
recovery R_u(ṁ, |v|, f) and its efficiency E = R_u R_o have exact derivatives by AD. The capacity
ṁ* solves R_u(ṁ*, |v|, f) = R* (the target recovery), so by the implicit function theorem
dṁ*/d|v| = −(∂R_u/∂|v|) / (∂R_u/∂ṁ), and likewise for f. Each point's velocity is the placement
ensemble's, with its exact gradient by the deck point's harmonics
(:mod:`pneuvib.deck.conveying_sensitivity`); its landings per period are constant while its motions
keep their event sequences, so they carry no derivative. :class:`ScreeningObjective` chains the two:
a CasADi Function of N deck points' harmonics with the exact Jacobian.
"""

from __future__ import annotations

import math

import casadi
import numpy as np

from pneuvib.deck.conveying_sensitivity import HARMONIC_NAMES, ConveyingSensitivity
from pneuvib.deck.particle_model import DeckHarmonics
from pneuvib.deck.deck_profile import one_way
from pneuvib.deck.screening import DeckPath, ScreeningModel, march_function
from pneuvib.dynamics.jacobian_callback import JacobianCallback
from pneuvib.exceptions import InputError

OBJECTIVES = ("capacity", "efficiency")
OMEGA_INDEX = HARMONIC_NAMES.index("angular_frequency")


class ScreeningSensitivity:
    """R_u, E and the capacity on N deck points, with their derivatives by each point's velocity and f.

    Args:
        model: The screening model (its feed, mesh and stratification).
        points: N.
    """

    def __init__(self, model: ScreeningModel, points: int):
        self.model, self.points = model, points
        classes = model.classes
        rate, frequency = casadi.SX.sym("rate"), casadi.SX.sym("frequency")
        distance, speed, landings = (casadi.SX.sym(name, points) for name in ("distance", "speed", "landings"))
        constants = [casadi.DM(np.atleast_1d(value)) for value in model.march_inputs()]
        flows = march_function(points, len(classes.shares))(rate, distance, speed, landings, frequency, *constants)
        feed, oversize = rate * casadi.DM(classes.shares), flows[:, -1]
        finer = casadi.DM(classes.finer(model.screen.aperture))
        coarser = 1.0 - finer
        recovery = casadi.dot(finer, feed - oversize) / casadi.dot(finer, feed)
        coarse = float(classes.shares @ (1.0 - classes.finer(model.screen.aperture)))
        efficiency = recovery * (casadi.dot(coarser, oversize) / casadi.dot(coarser, feed) if coarse > 0.0 else 1.0)
        inputs, names = [rate, distance, speed, landings, frequency], ["rate", "distance", "speed", "landings", "frequency"]
        depth = casadi.sum1(oversize) / (model.feed.bulk_density * model.width * speed[-1])  # at the discharge end [m]

        def with_derivatives(name: str, value, by: tuple) -> casadi.Function:
            """``value`` and its Jacobians by ``by`` (names among the inputs), as one Function."""
            symbols = dict(zip(names, inputs))
            outputs = [value] + [casadi.jacobian(value, symbols[key]) for key in by]
            return casadi.Function(name, inputs, outputs, names, [name] + [f"{name}_{key}" for key in by])

        self._recovery = with_derivatives("screen_recovery", recovery, ("rate", "speed", "frequency"))
        self._efficiency = with_derivatives("screen_efficiency", efficiency, ("speed", "frequency"))
        self._depth = with_derivatives("screen_discharge_depth", depth, ("rate", "speed", "frequency"))

    def figures(self, path: DeckPath, objective: str, target: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(the objective and the bed's depth at the discharge end at the objective's feed rate [m]),
        their derivatives by each point's v in the deck's order, shape (2, N), and by f, shape (2,):
        :meth:`gradient`'s, with the depth's at the capacity (its rate moving with v and f) or at the
        feed's rate."""
        value, by_speed, by_frequency = self._by_speed(path, objective, target)
        rate = value if objective == "capacity" else self.model.feed.mass_flow
        arguments = (path.distance, path.speed, path.landings, path.frequency)
        depth, h_rate, h_speed, h_frequency = (np.array(x).ravel() for x in self._depth(max(rate, 1e-12), *arguments))
        depth_by_speed, depth_by_frequency = h_speed, float(h_frequency[0])
        if objective == "capacity":  # ṁ* moves with |v| and f: dh = ∂h/∂|v| + ∂h/∂ṁ dṁ*/d|v|
            depth_by_speed = depth_by_speed + h_rate[0] * by_speed
            depth_by_frequency += float(h_rate[0]) * by_frequency
        by_velocity = np.vstack([self._by_velocity(path, by_speed), self._by_velocity(path, depth_by_speed)])
        return np.array([value, float(depth[0])]), by_velocity, np.array([by_frequency, depth_by_frequency])

    def gradient(self, path: DeckPath, objective: str, target: float) -> tuple[float, np.ndarray, float]:
        """(the objective, its derivatives by each point's v in the deck's order [per m/s], by f [per Hz])
        on ``path``: the capacity at ``target`` recovery [kg/s] or the efficiency at the feed's rate [-].
        Where the capacity is 0 (even a thin feed falls short) or at the search's end, its derivatives are 0.

        Raises:
            InputError: ``objective`` not one of ``OBJECTIVES``.
        """
        value, by_speed, by_frequency = self._by_speed(path, objective, target)
        return value, self._by_velocity(path, by_speed), by_frequency

    def _by_speed(self, path: DeckPath, objective: str, target: float) -> tuple[float, np.ndarray, float]:
        """:meth:`gradient`'s figure and its derivatives by each point's |v| in the path's order and by f."""
        if objective not in OBJECTIVES:
            raise InputError("objective", objective, "one of " + ", ".join(OBJECTIVES))
        arguments = (path.distance, path.speed, path.landings, path.frequency)
        if objective == "efficiency":
            value, by_speed, by_frequency = (np.array(x).ravel() for x in self._efficiency(self.model.feed.mass_flow, *arguments))
            return float(value[0]), by_speed, float(by_frequency[0])
        value, reason = self.model.capacity(path, target)
        if reason or value == 0.0:
            return value, np.zeros(self.points), 0.0
        _, by_rate, by_speed, by_frequency = (np.array(x).ravel() for x in self._recovery(value, *arguments))
        return value, -by_speed / by_rate[0], float(-by_frequency[0] / by_rate[0])

    @staticmethod
    def _by_velocity(path: DeckPath, by_speed: np.ndarray) -> np.ndarray:
        """Derivatives by |v| in the path's order as derivatives by v in the deck's order (|v| = sign(v) v)."""
        by_velocity = np.zeros(len(by_speed))
        by_velocity[path.order] = by_speed * np.sign(path.velocity)
        return by_velocity


class ScreeningObjective(JacobianCallback):
    """CasADi Function 'screening_objective': N deck points' harmonics h (6 N, in ``HARMONIC_NAMES``
    order per point, positions from −x to +x) → (the capacity [kg/s] or the efficiency [-], the bed's
    depth at the discharge end at that feed rate [m]), with the exact Jacobian. Where the flow does
    not run one way both are 0 with no derivative (a constraint on the velocities keeps the design
    away from there).

    Args:
        sensitivity: The particle model's (its placement ensemble's) sensitivities.
        screening: The screening model.
        positions: The deck points' positions [m], increasing, shape (N,).
        objective: "capacity" or "efficiency".
        target: The capacity's target recovery [-].
    """

    def __init__(self, sensitivity: ConveyingSensitivity, screening: ScreeningModel, positions, objective: str, target: float):
        self.sensitivity, self.positions = sensitivity, np.asarray(positions, dtype=float)
        self.screening = ScreeningSensitivity(screening, len(self.positions))
        self.objective, self.target = objective, target
        size = len(HARMONIC_NAMES)
        super().__init__("screening_objective", [size * len(self.positions)], 2, self._evaluate)

    def _evaluate(self, harmonics: np.ndarray):
        size, points = len(HARMONIC_NAMES), len(self.positions)
        velocities, landings = np.zeros(points), np.zeros(points)
        gradients = np.zeros((points, size))
        for i in range(points):
            found = self.sensitivity.gradient(DeckHarmonics(*harmonics[size * i : size * (i + 1)]))
            velocities[i], landings[i] = found.result.conveying_velocity, found.result.landings_per_period
            if found.gradient is not None:
                gradients[i] = found.gradient
        jacobian = np.zeros((2, size * points))
        if not one_way(velocities):
            return np.zeros(2), [jacobian]
        omega = harmonics[OMEGA_INDEX]
        path = DeckPath.of(self.positions, velocities, landings, omega / (2.0 * math.pi))
        values, by_velocity, by_frequency = self.screening.figures(path, self.objective, self.target)
        for i in range(points):
            jacobian[:, size * i : size * (i + 1)] = by_velocity[:, i : i + 1] * gradients[i][None, :]
        jacobian[:, OMEGA_INDEX] += by_frequency / (2.0 * math.pi)  # f = ω / 2π, every point's ω the design's
        return values, [jacobian]
