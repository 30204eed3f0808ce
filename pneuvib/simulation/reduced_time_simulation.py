"""Time simulation in the platform's own coordinates, through the closed-form chart, in C.

The state is the platform pose and its rate, with the chambers' pressures for the valve-fed
drive: y = (x, z, γ) for a planar machine (CM in the world x–z plane, z up; tilt),
y = (x, y, z, r_x, r_y, r_z) for a spatial one (CM; the attitude's rotation vector). The legs
follow from y by the chart, which closes every loop exactly, so there is nothing to drift and
nothing to project; the accelerations are the compiled reduced dynamics
(:mod:`pneuvib.dynamics.reduced_machine_dynamics`). CVODES (SUNDIALS, through CasADi) integrates
them with error control, one drive period per call, with no Python between its steps: its
variable-order Adams method, or BDF with Newton iterations for the chambers' stiff valves. The
full chain's :class:`~pneuvib.simulation.time_simulation.TimeSimulation` stays the reference
engine that this route is checked against.
"""

from __future__ import annotations

from typing import Optional

import casadi
import numpy as np

from pneuvib.dynamics.reduced_machine_dynamics import ReducedMachineDynamics
from pneuvib.exceptions import ComputationError
from pneuvib.interruption import interruptible
from pneuvib.machine.design_parameters import DesignParameters
from pneuvib.machine.parameters import Machine
from pneuvib.model.assembly import closure_violation
from pneuvib.simulation.time_simulation import SimulationSettings
from pneuvib.simulation.trajectory import Trajectory

STATE_SCALE = 1e-3  # [m, m/s, rad, rad/s]: the absolute tolerance is the relative one times this


class ReducedTimeSimulation:
    """Integrates a machine's reduced dynamics with CVODES (see the module's notes).

    The interface is :class:`~pneuvib.simulation.time_simulation.TimeSimulation`'s, so the
    steady-state loop (:func:`~pneuvib.steady_state.time_domain.steady_state_by_simulation`)
    runs either.

    Args:
        machine: The machine, planar or spatial, with any spring and drive model.
        settings: ``steps_per_period`` samples per period are output; ``integration_tolerance``
            sets CVODES' error control.
        dynamics: The machine's reduced dynamics, if already built.

    Raises:
        HardwareLimitError: A gas spring's charge for the design's k is out of its range.
    """

    def __init__(self, machine: Machine, settings: Optional[SimulationSettings] = None, *, dynamics=None):
        self.settings = settings or SimulationSettings(integrator="reduced")
        self.reduced = ReducedMachineDynamics.of(machine) if dynamics is None else dynamics
        self.machine_model = self.reduced.machine_model
        self.parameters = DesignParameters.from_machine(machine)
        self._design = self.parameters.to_vector()
        self._rhs = self.reduced.function
        self._integrators: dict = {}
        self._data = self.machine_model.chain.model.createData()
        self._last = None  # (q, v, reduced state) at the end of the last run

    @property
    def time_step(self) -> float:
        """Output sample spacing [s] (CVODES chooses its own steps between samples)."""
        return self.parameters.period / self.settings.steps_per_period

    def _integrator(self, steps: int) -> casadi.Function:
        """CVODES over ``steps`` output samples from a start time given as a parameter."""
        if steps not in self._integrators:
            n, a = self.reduced.coordinates, self.reduced.auxiliary_size
            state, time = casadi.SX.sym("x", 2 * n + a), casadi.SX.sym("t")
            parameters, start = casadi.SX.sym("p", 5), casadi.SX.sym("t0")
            ode = self._rhs(state, start + time, parameters)
            tolerance = self.settings.integration_tolerance
            options = {
                "reltol": tolerance,
                "abstol": tolerance * STATE_SCALE,  # the chambers' pressures, near 1e5 Pa, are held by the relative tolerance
                "linear_multistep_method": "bdf" if a else "adams",
                "nonlinear_solver_iteration": "newton" if a else "functional",
                "max_num_steps": 100_000,
            }
            grid = self.time_step * np.arange(1, steps + 1)
            self._integrators[steps] = casadi.integrator(
                "reduced_period", "cvodes", {"x": state, "t": time, "p": casadi.vertcat(parameters, start), "ode": ode}, 0.0, grid, options
            )
        return self._integrators[steps]

    def run(
        self, steps: int, t0: float = 0.0, q0: Optional[np.ndarray] = None, v0: Optional[np.ndarray] = None, w0: Optional[np.ndarray] = None
    ) -> Trajectory:
        """Integrate over ``steps`` output samples from (t0, q0, v0); the result holds steps + 1 samples.

        Args:
            steps: Output samples, :attr:`time_step` apart.
            t0: Start time [s].
            q0, v0: Start configuration and velocity of the full chain, as a trajectory's last
                sample holds them; None starts at rest at the reference pose.
            w0: The chambers' start pressures [Pa abs]; None takes those of the ideal drive at t = 0.

        Raises:
            ComputationError: CVODES failed (the state diverged or its step fell below its floor).
        """
        model, n = self.machine_model, self.reduced.coordinates
        if w0 is None:
            w0 = self.reduced.law.initial_auxiliary(self._design)
        if q0 is None:
            start = np.r_[self.reduced.reference_pose, np.zeros(n), w0]
        elif self._last is not None and np.array_equal(q0, self._last[0]) and np.array_equal(v0, self._last[1]):
            start = self._last[2]  # the last run's end, continued exactly
        else:
            pose = model.platform_poses(np.asarray(q0)[None, :])[0]
            rate = np.linalg.lstsq(self.reduced.chart.tangent(pose), np.asarray(v0), rcond=None)[0]
            start = np.r_[pose, rate, w0]
        try:
            with interruptible():
                states = self._integrator(steps)(x0=start, p=np.r_[self._design, t0])["xf"].full().T
        except RuntimeError as error:
            raise ComputationError.numerical(
                "the reduced time simulation",
                f"CVODES failed after t = {t0:.4g} s ({str(error).splitlines()[0]})",
                "check the machine's values, or use the full chain's integrator",
            ) from None
        states = np.vstack([start, states])
        if not np.all(np.isfinite(states)):
            raise ComputationError.numerical(
                "the reduced time simulation", f"its state diverged (not finite) after t = {t0:.4g} s", "check the machine's values"
            )
        beyond = self.reduced.chart.beyond_range(states[:, :n])
        if beyond:
            raise ComputationError.numerical(
                "the reduced time simulation",
                f"the platform left the chart's exact range ({beyond}) by t = {t0 + steps * self.time_step:.4g} s",
                "use the full chain's integrator",
            )
        q, v = self.reduced.chart.states(states[:, :n], states[:, n : 2 * n])
        if self.reduced.law.gas is not None:  # the compiled gas law checks no travel: a piston may not leave its cylinder
            strokes = q[:, np.asarray(self.reduced.slide_q, dtype=int)]
            for spring, column in zip(self.reduced.law.gas, strokes.T):
                spring.volumes(column)  # raises HardwareLimitError beyond the cylinder
        self._last = (q[-1], v[-1], states[-1])
        violation = float(np.max(np.abs(closure_violation(model.chain, self._data, q[-1]))))  # the chart's round-off
        return Trajectory(
            time=t0 + self.time_step * np.arange(steps + 1),
            q=q,
            v=v,
            platform_pose=states[:, :n],
            max_constraint_violation=violation,
            projections=0,
            auxiliary=states[:, 2 * n :],
        )
