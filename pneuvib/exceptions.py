"""Exceptions raised by pneuvib.

Every error pneuvib raises on purpose derives from :class:`PneuvibError`. The
subclasses carry the offending data as attributes, so that callers (the CLI,
notebooks, optimisation scripts) can react to them without parsing messages.
"""

from __future__ import annotations

import math
from typing import Any, Iterable


class PneuvibError(Exception):
    """Base class of all pneuvib errors.

    Each error belongs to one of the kinds that callers tell apart, and the command
    line exits with that kind's code: :class:`InputError` (bad input, 2),
    :class:`HardwareLimitError` (the hardware cannot deliver what was asked, 2),
    :class:`ComputationError` (a computation that failed: no convergence, an
    unreachable pose, 1) and :class:`OutputError` (a result cannot be written, 2).
    An interrupt is :class:`pneuvib.interruption.Interrupted` (a KeyboardInterrupt).

    Attributes:
        exit_code: The command line's exit code for this kind of error.
    """

    exit_code = 1


class InputError(PneuvibError):
    """Bad input: a machine file, a key or a value that is not allowed (exit code 2)."""

    exit_code = 2


class HardwareLimitError(PneuvibError):
    """What was asked lies beyond what the hardware can deliver: a stroke, a pressure, a
    singular pose, a violated feasibility item under ``--strict`` (exit code 2)."""

    exit_code = 2


class ComputationError(PneuvibError):
    """A computation that failed: no convergence, no equilibrium, an unreachable pose (exit code 1)."""

    exit_code = 1


class InvalidParameterError(InputError):
    """A machine parameter has a value outside what is allowed.

    Attributes:
        key: Dotted key of the parameter, e.g. ``supports.stiffness``.
        value: The rejected value.
        allowed: Human-readable description of the allowed values.
    """

    def __init__(self, key: str, value: Any, allowed: str):
        self.key = key
        self.value = value
        self.allowed = allowed
        super().__init__(f"{key} = {value!r} is not allowed: expected {allowed}")


class MissingKeyError(InputError):
    """A required machine parameter is missing.

    Attributes:
        key: Dotted key of the missing parameter.
    """

    def __init__(self, key: str):
        self.key = key
        super().__init__(f"missing required key '{key}'")


class UnknownKeyError(InputError):
    """A key does not name any machine parameter.

    Attributes:
        key: The dotted key that was given.
        valid_keys: The keys that are valid at that level.
    """

    def __init__(self, key: str, valid_keys: Iterable[str]):
        self.key = key
        self.valid_keys = sorted(valid_keys)
        super().__init__(f"unknown key '{key}'; valid keys here are: {', '.join(self.valid_keys)}")


class ClosureError(InputError):
    """A loop closure in a URDF cannot be turned into a constraint.

    Attributes:
        closure: Name of the closure element.
        reason: What went wrong.
    """

    def __init__(self, closure: str, reason: str):
        self.closure = closure
        self.reason = reason
        super().__init__(f"loop closure '{closure}': {reason}")


class SteadyStateNotReachedError(ComputationError):
    """The time simulation did not become periodic within the allowed periods.

    Attributes:
        periods: Periods simulated.
        change: Last period-to-period change of the CM path, relative to its size.
        tolerance: The tolerance that was asked for.
        stalled: The change had stopped falling.
        cause: Why, as far as the linear model tells (:data:`STEADY_STATE_CAUSES`): "unstable" (a
            mode grows), "undamped" (a mode that does not decay), "slow_transient" (the slowest mode
            decays over more periods than were allowed), "step" (the integration step is too long for
            the machine's fastest mode), "floor" (the change stalled at the simulation's accuracy
            floor) or "periods" (more periods would do).
        detail: The figures behind ``cause``, one sentence.
    """

    def __init__(self, periods: int, change: float, tolerance: float, stalled: bool = False, cause: str = "", detail: str = ""):
        self.periods = periods
        self.change = change
        self.tolerance = tolerance
        self.stalled = stalled
        self.cause = cause or ("floor" if stalled else "periods")
        self.detail = detail
        advice = {
            "unstable": "the machine is unstable: its motion grows away from the equilibrium, so it has no steady state "
            "(see pneuvib modes); stiffen the supports or change the layout",
            "undamped": "the machine is undamped or nearly so: its transient does not die out, so no simulation from rest "
            "becomes periodic; use the 'periodic' method (collocation), which solves the periodic orbit directly",
            "slow_transient": "the transient dies out too slowly for the periods allowed: use the 'periodic' method (collocation), which solves "
            "the periodic orbit directly, or allow more periods",
            "step": "the integration step is too long for the machine's fastest mode: use more steps per period, or the 'periodic' method (collocation)",
            "floor": "the change has stopped falling: that is the time simulation's accuracy floor here (its closure-drift "
            "projection); ask for a tolerance above it, use more steps per period, or use the 'periodic' method (collocation), "
            "which solves the periodic orbit directly",
            "periods": "allow more periods, or use the 'periodic' method (collocation)",
        }[self.cause]
        super().__init__(
            f"no steady state after {periods} periods: the CM path still changes by "
            f"{change:.2e} (relative) per period, tolerance {tolerance:.1e}; " + (f"{detail}; " if detail else "") + advice
        )


STEADY_STATE_CAUSES = ("unstable", "undamped", "slow_transient", "step", "floor", "periods")


class OutputError(PneuvibError):
    """A result file cannot be written, or an input file read (exit code 2).

    Attributes:
        path: The file asked for.
        reason: What went wrong.
    """

    def __init__(self, path: str, reason: str):
        self.path = path
        self.reason = reason
        super().__init__(f"cannot write '{path}': {reason}")

    exit_code = 2


class InputFileError(InputError):
    """An input file or folder cannot be read, or a machine file parsed.

    Attributes:
        path: The path given.
        reason: What went wrong.
        kind: What the file is, e.g. "machine file" (empty: said by the reason).
    """

    def __init__(self, path: str, reason: str, kind: str = ""):
        self.path, self.reason, self.kind = path, reason, kind
        super().__init__(f"cannot read {kind + ' ' if kind else ''}'{path}': {reason}")


class UnstableEquilibriumError(HardwareLimitError):
    """The machine's static equilibrium is unstable: it has no steady state about it to report.

    Attributes:
        growth_rates: Re λ of each growing mode of the linearised machine [1/s], descending.
        what: What was refused, e.g. "the linear steady state".
    """

    def __init__(self, growth_rates, what: str = "steady state"):
        self.growth_rates = tuple(float(r) for r in growth_rates)
        self.what = what
        rates = ", ".join(f"exp({rate:+.3g} t)" for rate in self.growth_rates)
        super().__init__(
            f"the machine's static equilibrium is unstable ({len(self.growth_rates)} growing mode(s): {rates}), so it has "
            f"no {what} about it: the supports may be too soft for the load they carry (the platform's weight and the mean drive force) "
            "(see pneuvib modes); stiffen supports.stiffness or change the layout"
        )


class BackendNotInstalledError(InputError):
    """An optional backend is not installed.

    Attributes:
        package: The missing Python package.
        hint: How to install it.
    """

    def __init__(self, package: str, hint: str):
        self.package = package
        self.hint = hint
        super().__init__(f"this needs the optional package '{package}': {hint}")


class StrokeLimitError(HardwareLimitError):
    """A prescribed motion drives a leg past its stroke limits.

    Attributes:
        leg: Name of the leg.
        time: First time the limit is passed [s], or None outside a motion.
        stroke: The stroke there [m].
        limit: The limit passed [m].
    """

    def __init__(self, leg: str, time, stroke: float, limit: float):
        self.leg = leg
        self.time = time
        self.stroke = stroke
        self.limit = limit
        self.excess = stroke - limit
        when = "" if time is None else f" at t = {time:.6g} s"
        super().__init__(
            f"{leg} leaves its stroke range{when}: stroke {stroke * 1e3:.4g} mm is "
            f"{abs(self.excess) * 1e3:.4g} mm beyond the limit {limit * 1e3:.4g} mm "
            "(stroke_limits.shortest/longest)"
        )


class SingularPoseError(HardwareLimitError):
    """A prescribed motion reaches a singular pose of the mechanism.

    Attributes:
        time: First singular sample [s].
        condition: Condition number of the velocity Jacobian there.
    """

    def __init__(self, time: float, condition: float):
        self.time = time
        self.condition = condition
        super().__init__(
            f"the platform reaches a singular pose at t = {time:.6g} s: the leg-rate Jacobian's condition number is {condition:.3g}"
        )


class PressureRangeError(HardwareLimitError):
    """A pressure, or the stiffness it would take, is outside what the cylinder allows.

    Attributes:
        leg: Leg name.
        quantity: What was asked for, e.g. "charge pressure" or "stiffness".
        value: The rejected value (SI).
        reachable: (lowest, highest) reachable values (SI).
    """

    def __init__(self, leg: str, quantity: str, value: float, reachable: tuple[float, float], unit: str):
        self.leg = leg
        self.quantity = quantity
        self.value = value
        self.reachable = reachable
        super().__init__(
            f"{leg}: {quantity} {value:.6g} {unit} is out of range; reachable: "
            f"{reachable[0]:.6g} .. {reachable[1]:.6g} {unit} (pneumatics.max_pressure sets the top)"
        )


class SweepMismatchError(InputError):
    """A sweep cannot add to an existing dataset: its definition differs from the one stored.

    Attributes:
        path: The dataset folder.
        differences: What differs, one sentence each.
    """

    def __init__(self, path: str, differences: list[str]):
        self.path = path
        self.differences = list(differences)
        super().__init__(
            f"the dataset '{path}' holds another sweep ({'; '.join(self.differences)}); it is left as it is: "
            "write to another folder, or run the dataset's own definition"
        )


class RunInterruptedError(PneuvibError):
    """A long run was interrupted (Ctrl-C or SIGTERM) after keeping what it had finished.

    Attributes:
        done: Work items kept.
        total: Work items in the run.
        signal_number: The signal that stopped it (2 for SIGINT, 15 for SIGTERM).
        resume_hint: How to go on.
    """

    def __init__(
        self, done: int, total: int, signal_number: int, what: str = "designs", resume_hint: str = "run the same command to resume"
    ):
        self.done = done
        self.total = total
        self.signal_number = signal_number
        self.resume_hint = resume_hint
        super().__init__(f"interrupted after {done} of {total} {what}; {resume_hint}")

    @property
    def exit_code(self) -> int:
        """The shell's convention for a process ended by a signal: 128 + the signal's number."""
        return 128 + self.signal_number


class InfeasibleError(HardwareLimitError):
    """A result the hardware cannot deliver, refused under ``--strict``.

    Attributes:
        violations: One sentence per violated item of the feasibility report.
    """

    def __init__(self, violations: list[str]):
        self.violations = list(violations)
        super().__init__("the hardware cannot do this (strict): " + "; ".join(self.violations))


class NumericalFailureError(ComputationError):
    """A computation broke down numerically (overflow, a singular matrix, a non-finite result).

    Attributes:
        what: What was being computed.
        reason: What broke.
        hint: What to try.
    """

    def __init__(self, what: str, reason: str, hint: str):
        self.what, self.reason, self.hint = what, reason, hint
        super().__init__(f"{what} failed numerically ({reason}); {hint}")


class ConvergenceError(ComputationError):
    """An iterative solver stopped short of its solution (its last iterate, where it reports one).

    Attributes:
        problem: What it solved (:data:`CONVERGENCE_PROBLEMS`): "assembly" (the loop closures from a
            configuration, Newton's method), "static equilibrium" (the loaded equilibrium, Newton's
            method), "periodic orbit" (the collocation, Newton's method) or "design" (a design
            problem, IPOPT).
        iterations: The solver's iterations.
        residual: The last iterate's largest residual: the closure violation [m], the last Newton
            step [m, rad] or the collocation residual; NaN for "design".
        status: The solver's status ("" where it gives none).
    """

    def __init__(self, problem: str, iterations: int, residual: float = float("nan"), status: str = ""):
        self.problem, self.iterations, self.residual, self.status = problem, int(iterations), float(residual), status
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
        super().__init__(message)


CONVERGENCE_PROBLEMS = ("assembly", "static equilibrium", "periodic orbit", "design")


class UnreachablePoseError(ComputationError):
    """No charge of the supports holds the platform at the asked pose.

    Attributes:
        pose: The pose asked for, by the chart's keys (x, z, tilt; or x, y, z, tilt_x, tilt_y,
            tilt_z) [m, rad].
        limits: The limits that stop it, one sentence each.
        imbalance: The last charge tried's platform acceleration per coordinate [m/s², rad/s²] when
            no charge balances the pose; None when a limit stops it (a stroke, or a chamber's range).
    """

    def __init__(self, pose: dict, limits: list[str], imbalance=None):
        self.pose = {key: float(value) for key, value in pose.items()}
        self.limits = list(limits)
        self.imbalance = None if imbalance is None else tuple(float(v) for v in imbalance)
        angles = [key.startswith("tilt") for key in self.pose]
        far = (
            ""
            if imbalance is None
            else "; the last charge tried leaves the platform accelerating by ("
            + ", ".join(f"{value:.3g} {'rad/s²' if angle else 'm/s²'}" for value, angle in zip(self.imbalance, angles))
            + ")"
        )
        where = ", ".join(
            f"{key} = {math.degrees(value):.4g} deg" if angle else f"{key} = {value * 1e3:.4g} mm"
            for (key, value), angle in zip(self.pose.items(), angles)
        )
        super().__init__(f"no charge of the supports holds the platform at {where}: " + "; ".join(self.limits) + far)
