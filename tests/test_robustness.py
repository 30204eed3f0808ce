"""No input breaks the tool: property-based machine files and command lines (hypothesis).

Every run ends in a result (exit 0) or in a one-line error (exit 2): never a traceback, never a
hang (each example has a deadline). Machine files are the reference one with a field perturbed:
zero, negative, NaN, inf or huge numbers, strings for numbers, missing, duplicated and unknown
keys, an empty leg list, duplicate leg names, coincident pivots.
"""

from __future__ import annotations

import json
import math
import tomllib
from datetime import timedelta

import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings, strategies as st  # noqa: E402

from pneuvib.cli.main import main  # noqa: E402
from pneuvib.machine import reference_machine_path  # noqa: E402

REFERENCE = tomllib.loads(reference_machine_path().read_text(encoding="utf-8"))
SECTIONS = [name for name, value in REFERENCE.items() if isinstance(value, dict)]
NUMBERS = st.sampled_from([0.0, -1.0, -1e-9, math.nan, math.inf, -math.inf, 1e300, 1e-300, 7.0])
VALUES = st.one_of(NUMBERS, st.sampled_from(["abc", "", True, [1, 2]]))
SETTINGS = settings(
    max_examples=int(__import__("os").environ.get("PNEUVIB_EXAMPLES", "40")),
    deadline=timedelta(seconds=30),
    suppress_health_check=[HealthCheck.function_scoped_fixture],
    derandomize=not __import__("os").environ.get("PNEUVIB_RANDOM"),
)


def toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    return repr(value)


def write_machine(data: dict, extra_lines: str = "") -> str:
    lines = []
    for name, value in data.items():
        if isinstance(value, dict):
            lines.append(f"[{name}]")
            lines += [f"{k} = {toml_value(v)}" for k, v in value.items()]
    for leg in data.get("legs", []):
        lines.append("[[legs]]")
        lines += [f"{k} = {toml_value(v)}" for k, v in leg.items()]
    return "\n".join(lines) + "\n" + extra_lines


@st.composite
def machine_files(draw):
    data = json.loads(json.dumps(REFERENCE, default=str))
    kind = draw(st.sampled_from(["value", "leg value", "missing", "unknown", "duplicate", "no legs", "same names", "coincident"]))
    extra = ""
    if kind == "value":
        section = draw(st.sampled_from(SECTIONS))
        key = draw(st.sampled_from(sorted(data[section])))
        data[section][key] = draw(VALUES)
    elif kind == "leg value":
        leg = draw(st.sampled_from(data["legs"]))
        leg[draw(st.sampled_from(sorted(leg)))] = draw(VALUES)
    elif kind == "missing":
        section = draw(st.sampled_from(SECTIONS))
        del data[section][draw(st.sampled_from(sorted(data[section])))]
    elif kind == "unknown":
        data[draw(st.sampled_from(SECTIONS))]["frobnicate"] = 1.0
    elif kind == "duplicate":
        section = draw(st.sampled_from(SECTIONS))
        key = sorted(data[section])[0]
        extra = f"[{section}]\n{key} = 1.0\n"  # the section (and its key) twice
    elif kind == "no legs":
        data["legs"] = []
        extra = "legs = []\n"
    elif kind == "same names":
        for leg in data["legs"]:
            leg["name"] = "leg1"
    else:  # coincident pivots, and a platform all but on the base
        data["geometry"]["pivot_height"] = draw(st.sampled_from([1e-9, 1e-4, 0.01]))
        for leg in data["legs"]:
            leg["platform_x"] = leg["base_x"]
    return write_machine(data, extra)


def run_in_process(argv, capsys):
    """(exit code, stdout, stderr) of the CLI run in this process: an escaping exception is a traceback."""
    try:
        code = main(argv)
    except SystemExit as exit_:  # argparse
        code = exit_.code
    out, err = capsys.readouterr()
    return code, out, err


@SETTINGS
@given(text=machine_files(), method=st.sampled_from(["linear", "periodic"]))
def test_machine_files_give_a_result_or_one_line_error(tmp_path_factory, capsys, text, method):
    path = tmp_path_factory.mktemp("machine") / "machine.toml"
    path.write_text(text, encoding="utf-8")
    code, out, err = run_in_process(["simulate", "--machine", str(path), "--method", method, "--json"], capsys)
    errors = [line for line in err.splitlines() if line.startswith("pneuvib: error")]
    if code == 0:
        data = json.loads(out)
        assert all(math.isfinite(data["ellipse"][k]) for k in ("xa", "za", "a", "b"))
        assert "feasibility" in data
    else:
        assert code == 2 and len(errors) == 1, err


ARGUMENTS = st.lists(
    st.sampled_from(
        [
            "--set",
            "supports.stiffness=nan",
            "supports.stiffness=-1",
            "drive.frequency=0",
            "drive.frequency=1e9",
            "--points",
            "0",
            "-3",
            "--method",
            "bogus",
            "linear",
            "--json",
            "--periods",
            "x",
            "--tolerance",
            "2",
            "--steps-per-period",
            "1e3",
            "legs.leg9.bore=1",
            "deck.length=2",
            "material.friction=inf",
            "=",
            "--strict",
            "--machine",
            "/nonexistent.toml",
        ]
    ),
    max_size=6,
)


@SETTINGS
@given(command=st.sampled_from(["simulate", "modes", "convey", "kinematics", "pneumatics"]), arguments=ARGUMENTS)
def test_command_lines_give_a_result_or_one_line_error(capsys, command, arguments):
    code, out, err = run_in_process([command, *arguments], capsys)
    assert code in (0, 2), (code, err)
    assert "Traceback" not in err
    if code == 2:
        assert err.strip(), "an error says what went wrong"


def test_numerical_failures_say_what_failed_and_what_to_try(reference_machine):
    """A periodic solve that does not converge, an equilibrium that is not found, a diverging
    simulation and an IPOPT failure: each a PneuvibError (exit 2 at the CLI) naming what to try."""
    from pneuvib.exceptions import ComputationError
    from pneuvib.linear import LinearModel
    from pneuvib.simulation import SimulationSettings
    from pneuvib.steady_state import SteadyStateEvaluator, simulate_machine

    evaluator = SteadyStateEvaluator("periodic")
    evaluator._models = {}  # a fresh evaluator whose orbit may take one Newton iteration only
    from pneuvib.machine.design_parameters import geometry_of
    from pneuvib.steady_state import PeriodicOrbit

    evaluator._models[geometry_of(reference_machine), PeriodicOrbit] = PeriodicOrbit(
        geometry_of(reference_machine), solver_options={"max_iter": 1}
    )
    (result,) = evaluator.steady_states([reference_machine])
    assert (
        isinstance(result, ComputationError) and result.problem == "periodic orbit" and "the 'time' method" in str(result)
    )  # the library's words; the CLI says --method time
    from pneuvib.dynamics.reduced_machine_dynamics import ReducedMachineDynamics
    from pneuvib.linear.linear_batch import LinearBatch
    from pneuvib.machine.design_parameters import nominal_vector

    with pytest.raises(ComputationError, match="supports.stiffness"):  # Newton given one iteration only
        LinearBatch(ReducedMachineDynamics(reference_machine), nominal_vector(reference_machine), iterations=1)
    heavy = reference_machine.with_overrides({"platform.mass": 1e300})
    with pytest.raises(ComputationError, match="physical range"):
        LinearModel(heavy)
    with pytest.raises(ComputationError, match="steps per period"):  # far too stiff for 16 steps a period
        simulate_machine(
            reference_machine.with_overrides({"supports.stiffness": 1e13}), SimulationSettings(steps_per_period=16), max_periods=5
        )
    assert "last iterate" in str(ComputationError.no_convergence("design", 3, status="Maximum_Iterations_Exceeded"))
