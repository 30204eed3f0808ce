"""Time simulation of a machine's constrained dynamics, with drift control."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from pneuvib.dynamics.machine_dynamics import MachineDynamics
from pneuvib.exceptions import ComputationError, InputError
from pneuvib.model.assembly import assemble, closure_violation, project_velocity
from pneuvib.simulation.commutator_free_rk4 import CommutatorFreeRK4
from pneuvib.simulation.trajectory import Trajectory


INTEGRATORS = ("full", "reduced")


@dataclass(frozen=True)
class SimulationSettings:
    """How to integrate.

    Attributes:
        steps_per_period: Integration steps per drive period; the step is
            T / steps_per_period [-].
        projection_tolerance: Closure violation above which a step's end
            state is projected back onto the closures [m].
        baumgarte_kp: Closure position gain [1/s²].
        baumgarte_kd: Closure velocity gain [1/s].
        integrator: ``"full"``: the full chain's constraint dynamics with the commutator-free RK4
            (:class:`TimeSimulation`, the reference, for every machine); ``"reduced"``: the
            platform's pose through the closed-form chart, integrated in C by CVODES
            (:class:`~pneuvib.simulation.reduced_time_simulation.ReducedTimeSimulation`; planar
            machines with linear or gas springs and the ideal drive). ``steps_per_period`` is then
            the output's samples per period, and the steps are CVODES' own.
        integration_tolerance: The reduced integrator's relative tolerance [-] (its absolute
            tolerance is this times 1 mm, 1 mm/s and 1 mrad).
    """

    steps_per_period: int = 64
    projection_tolerance: float = 1e-9
    baumgarte_kp: float = 100.0
    baumgarte_kd: float = 20.0
    integrator: str = "full"
    integration_tolerance: float = 1e-7

    def __post_init__(self):
        if self.integrator not in INTEGRATORS:
            raise InputError("integrator", self.integrator, "one of " + ", ".join(INTEGRATORS))
        if not 0.0 < self.integration_tolerance < 1e-2:
            raise InputError("integration_tolerance", self.integration_tolerance, "a number in (0, 0.01)")
        if not (isinstance(self.steps_per_period, int) and self.steps_per_period >= 8):
            raise InputError("steps_per_period", self.steps_per_period, "an integer >= 8")
        if not self.projection_tolerance > 0:
            raise InputError("projection_tolerance", self.projection_tolerance, "a number > 0 [m]")


class TimeSimulation:
    """Integrates a machine's closed-chain dynamics with the commutator-free RK4.

    Drift control is twofold: Baumgarte terms in the constraint dynamics
    pull small violations back, and any step that still ends above
    ``projection_tolerance`` is projected onto the closures (Gauss–Newton on
    q, least-norm correction of v).

    Args:
        dynamics: The machine's equations of motion.
        settings: Step and drift-control settings.
    """

    def __init__(self, dynamics: MachineDynamics, settings: Optional[SimulationSettings] = None):
        self.dynamics = dynamics
        self.settings = settings or SimulationSettings()
        self.machine_model = dynamics.machine_model
        self.chain = self.machine_model.chain
        self._data = self.chain.model.createData()
        self.integrator = CommutatorFreeRK4(
            self.chain.model,
            dynamics.acceleration,
            dynamics.auxiliary_rates if dynamics.auxiliary_size else None,
        )

    @property
    def parameters(self):
        """The design simulated (:class:`~pneuvib.machine.design_parameters.DesignParameters`)."""
        return self.dynamics.parameters

    @property
    def time_step(self) -> float:
        """Integration step [s]."""
        return self.dynamics.parameters.period / self.settings.steps_per_period

    def initial_state(self) -> tuple[np.ndarray, np.ndarray]:
        """The reference pose at rest: closures satisfied, zero velocity."""
        q = self.machine_model.reference_configuration()
        q = assemble(self.chain, q, data=self._data)
        return q, np.zeros(self.chain.model.nv)

    def run(
        self,
        steps: int,
        t0: float = 0.0,
        q0: Optional[np.ndarray] = None,
        v0: Optional[np.ndarray] = None,
        w0: Optional[np.ndarray] = None,
    ) -> Trajectory:
        """Integrate ``steps`` steps from (t0, q0, v0, w0); the result holds steps + 1 samples.

        Args:
            steps: Number of steps of :attr:`time_step`.
            t0: Start time [s].
            q0: Start configuration (assembled); None starts at the reference pose.
            v0: Start velocity (satisfying J v = 0); None starts at rest.
            w0: Start auxiliary states (chamber pressures [Pa]); None takes
                the leg forces' initial ones.
        """
        if q0 is None:
            q0, v_rest = self.initial_state()
            v0 = v_rest if v0 is None else v0
        v0 = np.zeros(self.chain.model.nv) if v0 is None else v0
        w0 = self.dynamics.initial_auxiliary() if w0 is None else w0
        dt = self.time_step
        qs = np.empty((steps + 1, self.chain.model.nq))
        vs = np.empty((steps + 1, self.chain.model.nv))
        ws = np.empty((steps + 1, len(w0)))
        qs[0], vs[0], ws[0] = q0, v0, w0
        worst = self._violation(q0)
        projections = 0
        q, v, w = q0, v0, w0
        for i in range(steps):
            q, v, w = self.integrator.step_with_auxiliary(t0 + i * dt, q, v, w, dt)
            violation = self._violation(q)
            if not (violation <= self.settings.projection_tolerance):
                if not np.isfinite(violation):
                    raise ComputationError.numerical(
                        "the time simulation",
                        f"its state diverged (not finite) by t = {t0 + (i + 1) * dt:.4g} s",
                        "use more steps per period, or check the machine's values",
                    )
                try:
                    q = assemble(self.chain, q, data=self._data)
                except ComputationError as error:
                    raise ComputationError.numerical(
                        "the time simulation",
                        f"its drift projection failed at t = {t0 + (i + 1) * dt:.4g} s ({error})",
                        "the step is too long for this machine's stiffness and masses: use more steps per period",
                    ) from None
                v = project_velocity(self.chain, self._data, q, v)
                violation = self._violation(q)
                projections += 1
            worst = max(worst, violation)
            qs[i + 1], vs[i + 1], ws[i + 1] = q, v, w
        return Trajectory(
            time=t0 + dt * np.arange(steps + 1),
            q=qs,
            v=vs,
            platform_pose=self.machine_model.platform_poses(qs),
            max_constraint_violation=worst,
            projections=projections,
            auxiliary=ws,
        )

    def _violation(self, q: np.ndarray) -> float:
        return float(np.max(np.abs(closure_violation(self.chain, self._data, q))))
