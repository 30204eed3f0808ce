"""The committed URDF in Drake, as it is: loaded by pydrake's Parser into a discrete MultibodyPlant
with the SAP solver (the only Drake solver that honours ball constraints), with the legs' springs,
dampers and drive added, it reproduces pneuvib's steady ellipse (0.1 %). SAP is first order in its
step, so the ellipse is extrapolated from two steps."""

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


def drake_harmonics(machine, step, periods=12):
    """(x_a, z_a, φ_x, φ_z, mean z) of the platform CM over the last of ``periods`` periods in Drake."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=step, discrete_contact_approximation="sap"), builder)
    Parser(plant).AddModels(str(URDF))
    lags = []
    for leg in machine.legs:
        joint = plant.GetJointByName(f"{leg.name}_slide")
        joint.set_default_damping(machine.supports.damping)
        plant.AddForceElement(PrismaticSpring(joint, 0.0, machine.supports.stiffness))  # at rest at the reference pose
        if leg.is_actuator:
            plant.AddJointActuator(f"{leg.name}_drive", joint)
            lags.append(machine.drive.phase_offset if leg.actuator == "lag" else 0.0)
    plant.Finalize()
    assert plant.num_constraints() == len(machine.legs)  # the six drake:ball_constraint closures
    drive = builder.AddSystem(Drive(machine, lags))
    builder.Connect(drive.get_output_port(0), plant.get_actuation_input_port())
    logger = LogVectorOutput(plant.get_state_output_port(), builder, publish_period=step)
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(periods * machine.drive.period)
    log = logger.FindLog(simulator.get_context())
    start = plant.GetJointByName("platform_joint").position_start()  # the planar joint: (x, z − H0, tilt)
    n = round(machine.drive.period / step)
    window = slice(log.sample_times().size - n - 1, log.sample_times().size - 1)
    t, x, z = log.sample_times()[window], log.data()[start][window], log.data()[start + 1][window] + machine.geometry.pivot_height
    omega = machine.drive.angular_frequency
    cx, cz = (2 * np.mean(s * np.exp(-1j * omega * t)) for s in (x, z))
    return np.array([abs(cx), abs(cz), np.angle(cx), np.angle(cz), z.mean()])


def test_drake_runs_the_committed_urdf_as_pneuvib_does(reference_machine, capsys):
    period = reference_machine.drive.period
    coarse, fine = drake_harmonics(reference_machine, period / 320), drake_harmonics(reference_machine, period / 640)
    extrapolated = 2 * fine - coarse  # first order in the step
    assert main(["simulate", "--json"]) == 0
    ours = json.loads(capsys.readouterr().out)
    e = ours["ellipse"]
    assert extrapolated[0] == pytest.approx(e["xa"], rel=1e-3) and extrapolated[1] == pytest.approx(e["za"], rel=1e-3)
    for found, expected in ((extrapolated[2], e["phase_x"]), (extrapolated[3], e["phase_z"])):
        assert math.remainder(found - expected, 2 * math.pi) == pytest.approx(0.0, abs=1e-3)
    assert extrapolated[4] == pytest.approx(ours["mean"]["z"], abs=1e-6)  # standing: welded to the world as it is
