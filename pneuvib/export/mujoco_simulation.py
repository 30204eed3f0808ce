"""Running the machine's MJCF in MuJoCo, an independent engine, to its steady state.

MuJoCo is optional: ``pip install mujoco`` (it is in pneuvib's ``dev`` extra).
"""

from __future__ import annotations

import time as clock
from dataclasses import dataclass

import numpy as np

from pneuvib.exceptions import InputError
from pneuvib.export.mjcf import actuator_name, machine_mjcf, platform_joints
from pneuvib.kinematics import inverse_kinematics_of
from pneuvib.model.mobility import layout_of
from pneuvib.urdf.machine_urdf import PLATFORM_JOINT
from pneuvib.forces.leg_force_law import LegForceLaw
from pneuvib.machine.design_parameters import nominal_vector
from pneuvib.machine.parameters import Machine
from pneuvib.ellipse.ellipse import Ellipse
from pneuvib.ellipse.harmonics import first_harmonic


def _import_mujoco():
    try:
        import mujoco
    except ImportError:
        raise InputError.not_installed("mujoco", "pip install mujoco, or pip install -e .[dev]") from None
    return mujoco


@dataclass(frozen=True)
class MujocoSteadyState:
    """MuJoCo's periodic platform response (world frame, z up).

    Attributes:
        ellipse: First-harmonic ellipse of the platform CM in the world x–z plane.
        mean: Centre of oscillation (x̄, z̄) [m], shape (2,).
        max_constraint_violation: Largest closure residual in the last period [m].
        wall_s: Wall time of the stepping [s].
        cm_amplitude, cm_phase: The first harmonics A cos(ωt + φ) of the CM's x, y, z [m], [rad], shape (3,).
        rotation_amplitude, rotation_phase: Those of the attitude's rotation vector [rad], shape (3,)
            (a planar platform turns about −y by its tilt).
    """

    ellipse: Ellipse
    mean: np.ndarray
    max_constraint_violation: float
    wall_s: float
    cm_amplitude: np.ndarray
    cm_phase: np.ndarray
    rotation_amplitude: np.ndarray
    rotation_phase: np.ndarray

    @classmethod
    def from_samples(cls, times: np.ndarray, poses: np.ndarray, omega: float, violation: float, wall: float) -> "MujocoSteadyState":
        """From the platform's poses (CM, rotation vector: (k, 6)) at ``times`` over one period."""
        fits = [first_harmonic(times, column, omega) for column in poses.T]  # (mean, amplitude, phase) each
        means, amplitudes, phases = (np.array(values) for values in zip(*fits))
        return cls(
            ellipse=Ellipse.from_harmonics(amplitudes[0], phases[0], amplitudes[2], phases[2]),
            mean=means[[0, 2]],
            max_constraint_violation=violation,
            wall_s=wall,
            cm_amplitude=amplitudes[:3],
            cm_phase=phases[:3],
            rotation_amplitude=amplitudes[3:],
            rotation_phase=phases[3:],
        )


class MujocoMachine:
    """The machine in MuJoCo, driven by F0 (sin(ωt − φ) + 1) on its actuators.

    Args:
        machine: The machine description, planar or spatial (linear springs, the ideal drive).
        timestep: MuJoCo's step [s]; rounded so that a period is a whole number of steps.
        closure_time_constant: Softness of the loop closures [s]; None takes
            twice the step, MuJoCo's stiffest safe choice.
    """

    def __init__(self, machine: Machine, *, timestep: float = 1e-4, closure_time_constant: float = None):
        mujoco = _import_mujoco()
        self.machine = machine
        self.steps_per_period = max(8, round(machine.drive.period / timestep))
        self.timestep = machine.drive.period / self.steps_per_period
        xml = machine_mjcf(machine, timestep=self.timestep, closure_time_constant=closure_time_constant or 2.0 * self.timestep)
        self.model = mujoco.MjModel.from_xml_string(xml)
        self._mujoco = mujoco
        self.law = LegForceLaw(machine)
        self.design = nominal_vector(machine)
        self.actuators = [self.model.actuator(actuator_name(machine.legs[i].name)).id for i in self.law.actuators]
        joints = platform_joints(machine)
        self.layout = layout_of(machine)
        if joints:  # one joint a chart coordinate, from the reference pose
            self.pose_address = [int(self.model.joint(name).qposadr[0]) for name, _, _ in joints]
        else:
            self.pose_address = int(self.model.joint(PLATFORM_JOINT).qposadr[0])  # x, y, z, then the quaternion w, x, y, z
        self.reference_pose = inverse_kinematics_of(machine).reference_pose

    def poses(self, qpos: np.ndarray) -> np.ndarray:
        """The platform's poses (the CM's world x, y, z [m], the attitude's rotation vector [rad]) of
        rows of MuJoCo's qpos, shape (k, 6)."""
        qpos = np.atleast_2d(qpos)
        if isinstance(self.pose_address, list):
            return self.layout.world_poses(self.reference_pose + qpos[:, self.pose_address])
        import pinocchio as pin

        start, poses = self.pose_address, np.zeros((len(qpos), 6))
        poses[:, :3] = qpos[:, start : start + 3]
        for k, (w, x, y, z) in enumerate(qpos[:, start + 3 : start + 7]):
            poses[k, 3:] = pin.log3(pin.Quaternion(w, x, y, z).toRotationMatrix())
        return poses

    def steady_state_rollout(self, tolerance: float = 1e-6, max_periods: int = 200) -> tuple[MujocoSteadyState, int]:
        """From rest, period by period, with pneuvib's own stopping rule (:func:`period_change`), each
        period's steps run in C by ``mujoco.rollout`` on the drive sampled at mid-step beforehand.

        Returns:
            The steady state of the last period, and the periods simulated.

        Raises:
            ComputationError: Still changing after ``max_periods``.
        """
        from mujoco import rollout

        from pneuvib.exceptions import ComputationError
        from pneuvib.steady_state.time_domain import period_change

        mujoco, model = self._mujoco, self.model
        data = mujoco.MjData(model)
        spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        state = np.empty(mujoco.mj_stateSize(model, spec))
        mujoco.mj_getState(model, data, state, spec)
        n, dt, omega = self.steps_per_period, self.timestep, self.machine.drive.angular_frequency
        steps = (np.arange(n) + 0.5) * dt
        previous, start = None, clock.perf_counter()
        for period in range(1, max_periods + 1):
            times = (period - 1) * n * dt + steps
            control = np.zeros((1, n, model.nu))
            control[0][:, self.actuators] = self.law.ideal_drive(times, self.design)
            states, _ = rollout.rollout(model, data, state[None], control)
            samples = np.vstack([state[None], states[0, :-1]])  # FULLPHYSICS: time, then qpos
            state = states[0, -1].copy()
            poses = self.poses(samples[:, 1 : 1 + model.nq])
            cm = poses[:, :3]
            if previous is not None and period_change(previous, cm) < tolerance:
                break
            previous = cm
        else:
            raise ComputationError.no_steady_state(max_periods, period_change(previous, cm), tolerance)
        wall = clock.perf_counter() - start
        return MujocoSteadyState.from_samples(samples[:, 0], poses, omega, float("nan"), wall), period

    def steady_state(self, periods: int = 12) -> MujocoSteadyState:
        """Step ``periods`` periods from rest; fit the last one."""
        mujoco, model = self._mujoco, self.model
        data = mujoco.MjData(model)
        omega, dt = self.machine.drive.angular_frequency, self.timestep
        n = self.steps_per_period
        times, qpos = np.empty(n), np.empty((n, model.nq))
        worst = 0.0
        start = clock.perf_counter()
        for step in range(periods * n):
            t = data.time
            data.ctrl[self.actuators] = self.law.ideal_drive(np.array([t + 0.5 * dt]), self.design)[0]  # at mid-step: second order in dt
            row = step - (periods - 1) * n
            if row >= 0:
                times[row], qpos[row] = t, data.qpos
            mujoco.mj_step(model, data)
            if row >= 0 and data.nefc:
                worst = max(worst, float(np.max(np.abs(data.efc_pos[: data.ne]))) if data.ne else 0.0)
        wall = clock.perf_counter() - start
        return MujocoSteadyState.from_samples(times, self.poses(qpos), omega, worst, wall)
