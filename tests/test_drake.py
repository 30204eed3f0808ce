"""The committed URDFs in Drake, as they are: loaded by pydrake's Parser into a discrete MultibodyPlant
with the SAP solver (the only Drake solver that honours ball constraints), with the legs' springs,
dampers and drive added, they reproduce pneuvib's steady motion (0.1 %), the planar machine's
ellipse and the spatial example's CM harmonics. SAP is first order in its step, so the results are
extrapolated from two steps."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

pytest.importorskip("pydrake", reason="drake is in the dev extra: pip install -e '.[dev]'")

from pydrake.multibody.parsing import Parser  # noqa: E402
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig  # noqa: E402
from pydrake.multibody.tree import PrismaticSpring  # noqa: E402
from pydrake.systems.analysis import Simulator  # noqa: E402
from pydrake.systems.framework import DiagramBuilder, LeafSystem  # noqa: E402
from pydrake.systems.primitives import LogVectorOutput  # noqa: E402

from conftest import REPOSITORY  # noqa: E402
from pneuvib.cli.main import main  # noqa: E402

URDF = REPOSITORY / "urdf" / "pneuvib_planar.urdf"


class Drive(LeafSystem):
    """F0 (sin(ωt − φ) + 1) on each actuator, written here from the machine's numbers."""

    def __init__(self, machine, lags):
        super().__init__()
        self.machine, self.lags = machine, lags
        self.DeclareVectorOutputPort("force", len(lags), self.calc)

    def calc(self, context, output):
        drive, t = self.machine.drive, context.get_time()
        output.SetFromVector([drive.force_amplitude * (math.sin(drive.angular_frequency * t - lag) + 1.0) for lag in self.lags])


def simulate_in_drake(machine, urdf, step, periods):
    """Drake's motion of ``machine`` from its URDF file as it is, with the legs' springs, dampers and
    drive added: (the plant, the sample times, the logged states). A floating platform (a spatial
    machine's, which Drake leaves free) starts at its reference pose, the CM at (0, 0, H0)."""
    from pydrake.math import RigidTransform

    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=step, discrete_contact_approximation="sap"), builder)
    Parser(plant).AddModels(str(urdf))
    lags = []
    for leg in machine.legs:
        joint = plant.GetJointByName(f"{leg.name}_slide")
        joint.set_default_damping(machine.supports.damping)
        plant.AddForceElement(PrismaticSpring(joint, 0.0, machine.supports.stiffness))  # at rest at the reference pose
        if leg.is_actuator:
            plant.AddJointActuator(f"{leg.name}_drive", joint)
            lags.append(machine.drive.phase_offset if leg.actuator == "lag" else 0.0)
    platform = plant.GetBodyByName("platform")
    if not plant.HasJointNamed("platform_joint"):
        plant.SetDefaultFloatingBaseBodyPose(platform, RigidTransform([0.0, 0.0, machine.geometry.pivot_height]))
    plant.Finalize()
    assert plant.num_constraints() == len(machine.legs)  # the six drake:ball_constraint closures
    drive = builder.AddSystem(Drive(machine, lags))
    builder.Connect(drive.get_output_port(0), plant.get_actuation_input_port())
    logger = LogVectorOutput(plant.get_state_output_port(), builder, publish_period=step)
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(periods * machine.drive.period)
    log = logger.FindLog(simulator.get_context())
    return plant, log.sample_times(), log.data()


def last_period_harmonics(machine, step, times, samples):
    """Mean and first harmonic c (x ≈ x̄ + Re(c e^{iωt})) of each row of ``samples`` over the last period."""
    n = round(machine.drive.period / step)
    window = slice(times.size - n - 1, times.size - 1)
    phases = np.exp(-1j * machine.drive.angular_frequency * times[window])
    return samples[:, window].mean(axis=1), 2 * np.mean(samples[:, window] * phases, axis=1)


def drake_harmonics(machine, step, periods=12):
    """(x_a, z_a, φ_x, φ_z, mean z) of the platform CM over the last of ``periods`` periods in Drake."""
    plant, times, states = simulate_in_drake(machine, URDF, step, periods)
    start = plant.GetJointByName("platform_joint").position_start()  # the planar joint: (x, z − H0, tilt)
    mean, (cx, cz) = last_period_harmonics(machine, step, times, states[start : start + 2])
    return np.array([abs(cx), abs(cz), np.angle(cx), np.angle(cz), mean[1] + machine.geometry.pivot_height])


def test_drake_runs_the_committed_urdf_as_pneuvib_does(reference_machine, capsys):
    period = reference_machine.drive.period
    coarse, fine = drake_harmonics(reference_machine, period / 320), drake_harmonics(reference_machine, period / 640)
    extrapolated = 2 * fine - coarse  # first order in the step
    assert main(["simulate", "--json"]) == 0
    ours = json.loads(capsys.readouterr().out)
    e = ours["ellipse"]
    # measured (python benchmarks/accuracy.py drake): xa 2.5e-5, za 1.8e-5 relative, phases 3.2e-6 rad, mean z 4e-10 m
    assert extrapolated[0] == pytest.approx(e["xa"], rel=2.5e-4) and extrapolated[1] == pytest.approx(e["za"], rel=2.5e-4)
    for found, expected in ((extrapolated[2], e["phase_x"]), (extrapolated[3], e["phase_z"])):
        assert math.remainder(found - expected, 2 * math.pi) == pytest.approx(0.0, abs=3e-5)
    assert extrapolated[4] == pytest.approx(ours["mean"]["z"], abs=5e-9)  # standing: welded to the world as it is


def test_drake_runs_the_spatial_urdf_as_pneuvib_does():
    """The committed spatial URDF (the example machine) as it is: Drake leaves the platform free, the
    six ball constraints close the legs; its steady CM harmonics, extrapolated in the step, against
    pneuvib's (the reduced time simulation, checked against the full chain and a hand-written 6-DOF
    model in tests/test_spatial_dynamics.py)."""
    from pneuvib.machine import load_machine
    from pneuvib.simulation import SimulationSettings
    from pneuvib.steady_state.time_domain import simulate_machine
    from test_spatial_machine import EXAMPLE

    machine = load_machine(EXAMPLE)
    period, harmonics = machine.drive.period, []
    for step in (period / 320, period / 640):
        plant, times, states = simulate_in_drake(machine, REPOSITORY / "urdf" / "pneuvib_spatial.urdf", step, periods=30)
        start = plant.GetBodyByName("platform").floating_positions_start()  # quaternion (w, x, y, z), then the position
        harmonics.append(last_period_harmonics(machine, step, times, states[start + 4 : start + 7])[1])
    extrapolated = 2 * harmonics[1] - harmonics[0]  # first order in the step
    ours = simulate_machine(machine, SimulationSettings(integrator="reduced"), tolerance=1e-8)
    # measured (python benchmarks/accuracy.py drake): 3.8e-5 relative in the amplitudes, 2.2e-5 rad in the phases
    assert np.allclose(np.abs(extrapolated), ours.cm_amplitude, rtol=4e-4)
    assert np.allclose(np.angle(extrapolated), ours.cm_phase, rtol=0, atol=2e-4)
