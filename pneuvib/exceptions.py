"""Exceptions raised by pneuvib.

Every error pneuvib raises on purpose is one of four kinds, the ones callers tell
apart, each with the command line's exit code:

- :class:`InputError`: bad input, a machine file, a key or a value that is not allowed (2);
- :class:`HardwareLimitError`: the hardware cannot deliver what was asked (2);
- :class:`ComputationError`: a computation that failed, no convergence, an unreachable pose (1);
- :class:`OutputError`: a result cannot be written (2).

An interrupt is the fifth kind, :class:`pneuvib.interruption.Interrupted` (a
``KeyboardInterrupt``, so that no ``except Exception`` swallows it).

An error says which of its kind's cases it is in ``case`` (the name of the
constructor that made it, e.g. ``HardwareLimitError.stroke``), and carries that
case's figures as attributes and in ``data``, so that a notebook or a script can
react to it without parsing its message.
"""

from __future__ import annotations

import math
from typing import Any, Iterable


class PneuvibError(Exception):
    """Base class of all pneuvib errors.

    Attributes:
        case: Which case of its kind the error is, e.g. "stroke" for a leg beyond its stroke.
        data: The case's figures by name; each is an attribute too.
        exit_code: The command line's exit code for this kind of error.
    """

    exit_code = 1

    def __init__(self, message: str, case: str = "", **data: Any):
        super().__init__(message)
        self.case = case
        self.data = data
        self.__dict__.update(data)

    @classmethod
    def _made(cls, message: str, case: str, **data: Any):
        """An error of this kind, built past a subclass's own ``__init__``."""
        error = cls.__new__(cls)
        PneuvibError.__init__(error, message, case, **data)
        return error

    def __reduce__(self):
        """Pickled by message, case and data, so that it crosses a process boundary (a sweep's workers)."""
        return _rebuilt, (type(self), str(self), self.case, self.data)


def _rebuilt(cls, message: str, case: str, data: dict):
    return cls._made(message, case, **data)


class InputError(PneuvibError):
    """Bad input: a machine file, a key or a value that is not allowed (exit code 2).

    ``InputError(key, value, allowed)`` is a value outside what is allowed (case "invalid").

    Attributes:
        key: Dotted key of the input, e.g. ``supports.stiffness`` (the file's path for "unreadable").
        value: The rejected value (None where there is none).
        allowed: Human-readable description of what is allowed.
    """

    exit_code = 2

    def __init__(self, key: str, value: Any, allowed: str):
        super().__init__(f"{key} = {value!r} is not allowed: expected {allowed}", "invalid", key=key, value=value, allowed=allowed)

    @classmethod
    def missing(cls, key: str) -> "InputError":
        """A required key is missing."""
        return cls._made(f"missing required key '{key}'", "missing", key=key, value=None, allowed="a value")

    @classmethod
    def unknown(cls, key: str, valid_keys: Iterable[str]) -> "InputError":
        """A key names no parameter; ``valid_keys`` are the ones valid at its level."""
        valid = sorted(valid_keys)
        return cls._made(
            f"unknown key '{key}'; valid keys here are: {', '.join(valid)}",
            "unknown",
            key=key,
            value=None,
            allowed="one of " + ", ".join(valid),
            valid_keys=valid,
        )

    @classmethod
    def closure(cls, closure: str, reason: str) -> "InputError":
        """A loop closure of a URDF cannot be turned into a constraint."""
        return cls._made(f"loop closure '{closure}': {reason}", "closure", key=closure, value=None, allowed=reason, reason=reason)

    @classmethod
    def unreadable(cls, path: str, reason: str, kind: str = "") -> "InputError":
        """An input file or folder cannot be read, or parsed; ``kind`` says what it is, e.g. "machine file"."""
        return cls._made(
            f"cannot read {kind + ' ' if kind else ''}'{path}': {reason}",
            "unreadable",
            key=str(path),
            value=None,
            allowed=reason,
            path=path,
            reason=reason,
            kind=kind,
        )

    @classmethod
    def not_installed(cls, package: str, hint: str) -> "InputError":
        """An optional package is not installed; ``hint`` says how to install it."""
        return cls._made(
            f"this needs the optional package '{package}': {hint}",
            "not_installed",
            key=package,
            value=None,
            allowed=hint,
            package=package,
            hint=hint,
        )

    @classmethod
    def mismatch(cls, path: str, differences: list[str]) -> "InputError":
        """A sweep cannot add to the dataset at ``path``: its definition differs, as ``differences`` say."""
        differences = list(differences)
        return cls._made(
            f"the dataset '{path}' holds another sweep ({'; '.join(differences)}); it is left as it is: "
            "write to another folder, or run the dataset's own definition",
            "mismatch",
            key=str(path),
            value=None,
            allowed="the dataset's own definition",
            path=path,
            differences=differences,
        )


class HardwareLimitError(PneuvibError):
    """What was asked lies beyond what the hardware can deliver: a stroke, a pressure, a singular
    pose, an unstable equilibrium, a violated feasibility item under ``--strict`` (exit code 2)."""

    exit_code = 2

    @classmethod
    def stroke(cls, leg: str, time, stroke: float, limit: float) -> "HardwareLimitError":
        """A motion drives ``leg`` past a stroke limit [m]: first at ``time`` [s] (None outside a motion)."""
        excess = stroke - limit
        when = "" if time is None else f" at t = {time:.6g} s"
        return cls._made(
            f"{leg} leaves its stroke range{when}: stroke {stroke * 1e3:.4g} mm is {abs(excess) * 1e3:.4g} mm beyond the limit "
            f"{limit * 1e3:.4g} mm (stroke_limits.shortest/longest)",
            "stroke",
            leg=leg,
            time=time,
            stroke=stroke,
            limit=limit,
            excess=excess,
        )

    @classmethod
    def singular(cls, time: float, condition: float) -> "HardwareLimitError":
        """A motion reaches a singular pose at ``time`` [s], where the leg-rate Jacobian's condition number is ``condition``."""
        return cls._made(
            f"the platform reaches a singular pose at t = {time:.6g} s: the leg-rate Jacobian's condition number is {condition:.3g}",
            "singular",
            time=time,
            condition=condition,
        )

    @classmethod
    def pressure(cls, leg: str, quantity: str, value: float, reachable: tuple[float, float], unit: str) -> "HardwareLimitError":
        """A ``quantity`` of ``leg`` (a charge pressure, a stiffness) is outside the ``reachable`` (lowest, highest) [SI]."""
        return cls._made(
            f"{leg}: {quantity} {value:.6g} {unit} is out of range; reachable: {reachable[0]:.6g} .. {reachable[1]:.6g} {unit} "
            "(pneumatics.max_pressure sets the top)",
            "pressure",
            leg=leg,
            quantity=quantity,
            value=value,
            reachable=reachable,
        )

    @classmethod
    def unstable(cls, growth_rates, what: str = "steady state") -> "HardwareLimitError":
        """The static equilibrium is unstable, with modes growing as exp(rate t) [1/s]: it has no ``what`` about it."""
        rates = tuple(float(rate) for rate in growth_rates)
        listed = ", ".join(f"exp({rate:+.3g} t)" for rate in rates)
        return cls._made(
            f"the machine's static equilibrium is unstable ({len(rates)} growing mode(s): {listed}), so it has no {what} about "
            "it: the supports may be too soft for the load they carry (the platform's weight and the mean drive force) "
            "(see pneuvib modes); stiffen supports.stiffness or change the layout",
            "unstable",
            growth_rates=rates,
            what=what,
        )

    @classmethod
    def infeasible(cls, violations: list[str]) -> "HardwareLimitError":
        """A result the hardware cannot deliver, refused under ``--strict``: one sentence per violated item."""
        violations = list(violations)
        return cls._made("the hardware cannot do this (strict): " + "; ".join(violations), "infeasible", violations=violations)


STEADY_STATE_CAUSES = ("unstable", "undamped", "slow_transient", "step", "floor", "periods")
CONVERGENCE_PROBLEMS = ("assembly", "static equilibrium", "periodic orbit", "design")


class ComputationError(PneuvibError):
    """A computation that failed: no convergence, no steady state, an unreachable pose (exit code 1)."""

    exit_code = 1

    @classmethod
    def no_steady_state(
        cls, periods: int, change: float, tolerance: float, stalled: bool = False, cause: str = "", detail: str = ""
    ) -> "ComputationError":
        """The time simulation did not become periodic within ``periods``.

        Args:
            periods: Periods simulated.
            change: Last period-to-period change of the CM path, relative to its size.
            tolerance: The tolerance asked for.
            stalled: The change had stopped falling.
            cause: Why, as far as the linear model tells (:data:`STEADY_STATE_CAUSES`): "unstable" (a
                mode grows), "undamped" (a mode that does not decay), "slow_transient" (the slowest
                mode decays over more periods than were allowed), "step" (the integration step is too
                long for the fastest mode), "floor" (the change stalled at the simulation's accuracy
                floor) or "periods" (more periods would do).
            detail: The figures behind ``cause``, one sentence.
        """
        cause = cause or ("floor" if stalled else "periods")
        advice = {
            "unstable": "the machine is unstable: its motion grows away from the equilibrium, so it has no steady state "
            "(see pneuvib modes); stiffen the supports or change the layout",
            "undamped": "the machine is undamped or nearly so: its transient does not die out, so no simulation from rest "
            "becomes periodic; use the 'periodic' method (collocation), which solves the periodic orbit directly",
            "slow_transient": "the transient dies out too slowly for the periods allowed: use the 'periodic' method (collocation), which "
            "solves the periodic orbit directly, or allow more periods",
            "step": "the integration step is too long for the machine's fastest mode: use more steps per period, or the 'periodic' "
            "method (collocation)",
            "floor": "the change has stopped falling: that is the time simulation's accuracy floor here (its closure-drift "
            "projection); ask for a tolerance above it, use more steps per period, or use the 'periodic' method (collocation), "
            "which solves the periodic orbit directly",
            "periods": "allow more periods, or use the 'periodic' method (collocation)",
        }[cause]
        return cls._made(
            f"no steady state after {periods} periods: the CM path still changes by {change:.2e} (relative) per period, tolerance "
            f"{tolerance:.1e}; " + (f"{detail}; " if detail else "") + advice,
            "no_steady_state",
            periods=periods,
            change=change,
            tolerance=tolerance,
            stalled=stalled,
            cause=cause,
            detail=detail,
        )

    @classmethod
    def numerical(cls, what: str, reason: str, hint: str) -> "ComputationError":
        """``what`` broke down numerically (overflow, a singular matrix, a non-finite result) for ``reason``; ``hint`` says what to try."""
        return cls._made(f"{what} failed numerically ({reason}); {hint}", "numerical", what=what, reason=reason, hint=hint)

    @classmethod
    def no_convergence(cls, problem: str, iterations: int, residual: float = float("nan"), status: str = "") -> "ComputationError":
        """An iterative solver stopped short of its solution (its last iterate, where it reports one).

        Args:
            problem: What it solved (:data:`CONVERGENCE_PROBLEMS`): "assembly" (the loop closures from
                a configuration, Newton's method), "static equilibrium" (the loaded equilibrium,
                Newton's method), "periodic orbit" (the collocation, Newton's method) or "design" (a
                design problem, IPOPT).
            iterations: The solver's iterations.
            residual: The last iterate's largest residual: the closure violation [m], the last Newton
                step [m, rad] or the collocation residual; NaN for "design".
            status: The solver's status ("" where it gives none).
        """
        message = {
            "assembly": f"the mechanism does not assemble: closure violation {residual:.3e} m after {iterations} Newton iterations",
            "static equilibrium": f"no static equilibrium: Newton's step is still {residual:.3e} after {iterations} iterations; the legs "
            "may not hold the platform up (too soft, or the platform too heavy for them): try a stiffer supports.stiffness, or the "
            "'time' method, which needs no equilibrium",
            "periodic orbit": f"the periodic orbit was not found: Newton stopped after {iterations} iterations ({status or 'no status'}) "
            f"with a collocation residual of {residual:.2e}; try the 'time' method, which follows the transient, or a design nearer "
            "one whose orbit is known",
            "design": f"IPOPT did not converge ({status}, {iterations} iterations); its last iterate is reported above. Try other "
            "bounds or another target, or pass ipopt.max_iter through DesignProblem(solver_options=...) in Python",
        }[problem]
        return cls._made(message, "no_convergence", problem=problem, iterations=int(iterations), residual=float(residual), status=status)

    @classmethod
    def unreachable(cls, pose: dict, limits: list[str], imbalance=None) -> "ComputationError":
        """No charge of the supports holds the platform at ``pose``.

        Args:
            pose: The pose asked for, by the chart's keys (x, z, tilt; or x, y, z, tilt_x, tilt_y,
                tilt_z) [m, rad].
            limits: The limits that stop it, one sentence each.
            imbalance: The last charge tried's platform acceleration per coordinate [m/s², rad/s²]
                when no charge balances the pose; None when a limit stops it (a stroke, or a
                chamber's range).
        """
        pose = {key: float(value) for key, value in pose.items()}
        imbalance = None if imbalance is None else tuple(float(v) for v in imbalance)
        angles = [key.startswith("tilt") for key in pose]
        far = (
            ""
            if imbalance is None
            else "; the last charge tried leaves the platform accelerating by ("
            + ", ".join(f"{value:.3g} {'rad/s²' if angle else 'm/s²'}" for value, angle in zip(imbalance, angles))
            + ")"
        )
        where = ", ".join(
            f"{key} = {math.degrees(value):.4g} deg" if angle else f"{key} = {value * 1e3:.4g} mm"
            for (key, value), angle in zip(pose.items(), angles)
        )
        return cls._made(
            f"no charge of the supports holds the platform at {where}: " + "; ".join(limits) + far,
            "unreachable",
            pose=pose,
            limits=list(limits),
            imbalance=imbalance,
        )

    @classmethod
    def engine(cls, engine: str, line: str) -> "ComputationError":
        """An external engine (a DEM code) failed; ``line`` is its own last error line."""
        return cls._made(f"{engine} failed: {line}", "engine", engine=engine, line=line)


class OutputError(PneuvibError):
    """A result file cannot be written (exit code 2).

    Attributes:
        path: The file asked for.
        reason: What went wrong.
    """

    exit_code = 2

    def __init__(self, path: str, reason: str):
        super().__init__(f"cannot write '{path}': {reason}", "unwritable", path=path, reason=reason)
