"""Machine files: the shipped reference, overrides and validation."""

from __future__ import annotations

import math

import pytest

from conftest import REPOSITORY
from pneuvib.exceptions import InputError
from pneuvib.machine import load_machine, reference_machine_path

SHARED_REFERENCE = REPOSITORY.parent / "shared" / "reference_machine.toml"


@pytest.mark.skipif(
    not SHARED_REFERENCE.exists(),
    reason="no ../shared/reference_machine.toml beside this checkout: the project's shared folder is laid beside it in CI, so only there is the shipped copy compared with it",
)
def test_shipped_reference_machine_is_the_shared_one():
    assert reference_machine_path().read_bytes() == SHARED_REFERENCE.read_bytes(), (
        "pneuvib/machine/reference_machine.toml is out of sync with ../shared/reference_machine.toml: copy it again"
    )


def test_reference_machine_values(reference_machine):
    m = reference_machine
    assert m.platform.mass == 12.078
    assert m.supports.stiffness == 1.0e5 and m.supports.damping == 1.5e3
    assert m.drive.angular_frequency == pytest.approx(2 * math.pi * 16)
    assert [leg.name for leg in m.legs] == ["leg1", "leg3", "leg2", "leg5", "leg4", "leg6"]
    assert [leg.name for leg in m.legs if leg.is_actuator] == ["leg2", "leg5"]


def test_paper_leg_angles(reference_machine):
    """The assumed pivot layout reproduces the paper's beta_2,5 and beta_1,4."""
    height = reference_machine.geometry.pivot_height
    angles = {leg.name: math.degrees(math.atan2(height, abs(leg.platform_x - leg.base_x))) for leg in reference_machine.legs}
    assert angles["leg2"] == pytest.approx(41.42367, abs=1e-4)
    assert angles["leg1"] == pytest.approx(43.667781, abs=1e-4)


def test_overrides_are_typed_and_do_not_touch_the_original(reference_machine):
    m = reference_machine.with_overrides(["supports.stiffness=7e4", "leg_masses.piston=1e-6", "legs.leg1.bore=0.03"])
    assert m.supports.stiffness == 70000.0 and isinstance(m.supports.stiffness, float)
    assert m.leg_masses.piston == 1e-6
    assert m.leg("leg1").bore == 0.03 and m.leg("leg3").bore == 0.032
    assert reference_machine.supports.stiffness == 1.0e5
    assert load_machine(overrides={"drive.frequency": 20}).drive.frequency == 20.0


@pytest.mark.parametrize(
    "override, key, fragment",
    [
        ("platform.mass=0", "platform.mass", "> 0"),
        ("leg_masses.cylinder=-1", "leg_masses.cylinder", "> 0"),
        ("supports.stiffness=0", "supports.stiffness", "> 0"),
        ("supports.damping=-1", "supports.damping", ">= 0"),
        ("drive.frequency=0", "drive.frequency", "> 0"),
        ("legs.leg2.bore=0", "legs.leg2.bore", "> 0"),
        ("legs.leg2.bore=-0.04", "legs.leg2.bore", "> 0"),
        ("platform.mass='heavy'", "platform.mass", "a number"),
        ("legs.leg2.actuator='both'", "legs.leg2.actuator", "'lead', 'lag'"),
        ("geometry.pivot_height=0", "geometry.pivot_height", "> 0"),
    ],
)
def test_invalid_values_name_key_value_and_allowed(reference_machine, override, key, fragment):
    with pytest.raises(InputError) as caught:
        reference_machine.with_overrides([override])
    assert caught.value.key == key
    assert key in str(caught.value) and fragment in str(caught.value)


def test_zero_length_leg_is_rejected(reference_machine):
    """A leg whose pivots coincide: zero height and equal x."""
    with pytest.raises(InputError) as caught:
        reference_machine.with_overrides(["geometry.pivot_height=0", "legs.leg1.platform_x=-0.381905"])
    assert "pivot_height" in caught.value.key or "leg1" in caught.value.key


@pytest.mark.parametrize("override", ["supports.stiff=1", "nothing.here=1", "legs.leg9.bore=0.03", "supports=1"])
def test_unknown_keys_list_the_valid_ones(reference_machine, override):
    with pytest.raises(InputError) as caught:
        reference_machine.with_overrides([override])
    assert caught.value.valid_keys


def test_override_syntax(reference_machine):
    with pytest.raises(InputError) as caught:
        reference_machine.with_overrides(["supports.stiffness"])
    assert caught.value.key == "override" and caught.value.value == "supports.stiffness" and "KEY=VALUE" in caught.value.allowed


def test_file_errors(tmp_path):
    text = reference_machine_path().read_text()
    missing = tmp_path / "missing.toml"
    missing.write_text(text.replace("damping = 1.5e3", ""))
    with pytest.raises(InputError) as caught:
        load_machine(missing)
    assert caught.value.key == "supports.damping"
    unknown = tmp_path / "unknown.toml"
    unknown.write_text(text.replace("[supports]", "[supports]\nspring_colour = 'red'"))
    with pytest.raises(InputError) as caught:
        load_machine(unknown)
    assert caught.value.key == "supports.spring_colour" and "supports.stiffness" in caught.value.valid_keys
    broken = tmp_path / "broken.toml"
    broken.write_text("[platform\n")
    with pytest.raises(InputError) as caught:
        load_machine(broken)
    assert caught.value.kind == "machine file" and "invalid TOML" in caught.value.reason
    with pytest.raises(InputError):
        load_machine(tmp_path / "absent.toml")


def test_a_saved_machine_loads_as_the_machine_it_was_saved_from(tmp_path):
    """save_machine writes the file with the overrides applied: reading it back gives the same machine,
    and the header comes first as comments."""
    from pneuvib.machine import save_machine

    overrides = ["supports.stiffness=7e4", "legs.leg1.bore=0.03", "drive.phase_offset=-0.3"]
    saved = save_machine(tmp_path / "saved.toml", None, overrides, header=["from a test", "", "second line"])
    assert saved == load_machine(None, overrides)
    assert load_machine(tmp_path / "saved.toml") == saved
    assert (tmp_path / "saved.toml").read_text().startswith("# from a test\n#\n# second line\n\n[platform]\n")
    assert save_machine(tmp_path / "plain.toml") == load_machine()  # no overrides: the reference machine itself


def test_an_invalid_machine_is_not_saved(tmp_path):
    from pneuvib.exceptions import OutputError
    from pneuvib.machine import save_machine

    with pytest.raises(InputError):
        save_machine(tmp_path / "bad.toml", None, ["supports.stiffness=-1"])
    with pytest.raises(OutputError):
        save_machine(tmp_path / "absent" / "m.toml")
    assert list(tmp_path.iterdir()) == []


def test_a_machine_without_the_papers_sections_runs_every_command(tmp_path):
    """[kinematics] and [paper_results] are the paper's: a user's own machine file leaves them
    out. Its steady state equals the reference machine's (they change nothing of the dynamics);
    kinematics then asks for --ellipse, the paper problem compares with nominal only."""
    import json

    from command_line import run

    kept, skipping = [], False
    for line in reference_machine_path().read_text(encoding="utf-8").splitlines():
        if line.startswith("["):
            skipping = line.strip() in ("[kinematics]", "[paper_results]")
        if not skipping:
            kept.append(line)
    own = tmp_path / "own.toml"
    own.write_text("\n".join(kept) + "\n", encoding="utf-8")
    machine = load_machine(own)
    assert machine.kinematics is None and machine.paper_results is None
    ours = json.loads(run("simulate", "--machine", own, "--method", "periodic", "--json").stdout)
    reference = json.loads(run("simulate", "--method", "periodic", "--json").stdout)
    assert ours["ellipse"] == reference["ellipse"]
    missing = run("kinematics", "--machine", own)
    assert missing.returncode == 2 and "--ellipse" in missing.stderr and "[kinematics]" in missing.stderr
    assert run("kinematics", "--machine", own, "--ellipse", "a=2e-3,b=5e-4").returncode == 0
    refused = run("view", "--machine", own, "--from", "kinematics", "--no-browser")
    assert refused.returncode == 2 and "[kinematics]" in refused.stderr
    optimum = run("optimize", "--machine", own, "--json")
    assert optimum.returncode == 0, optimum.stderr
    assert set(json.loads(optimum.stdout)["comparison"]) == {"nominal"}
