"""The design studio's widgets, driven as a user's clicks would: each move refreshes every output, and
the outputs move as the physics says (checked against closed forms written here)."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("ipywidgets")

from pneuvib.viewer.design_studio import CONTROLS, DesignStudio, DesignStudy  # noqa: E402


@pytest.fixture(scope="module")
def studio():
    studio = DesignStudio("reference", viewer=False)
    yield studio
    studio.close()


def test_every_control_refreshes_the_outputs(studio):
    assert set(studio.controls) == set(CONTROLS)
    for name, slider in studio.controls.items():
        before, count = studio.result, studio.refreshes
        slider.value = slider.value + 10 * slider.step
        assert studio.refreshes == count + 1, name
        assert studio.result is not before and not studio.result.error, name
        assert studio.status.value.startswith("CM ellipse") and len(studio.marks.children) == len(studio.result.feasibility)
        slider.value = slider.value - 10 * slider.step


def test_the_ellipse_follows_the_force_amplitude(studio):
    """The linear model's response is proportional to F0 but for the equilibrium's shift under the
    mean force F0 (a geometric stiffening of second order): a(500 N) / a(400 N) = 1.25 to 0.5 %."""
    slider = studio.controls["force_amplitude"]
    slider.value = 400.0
    low = studio.result.ellipse["a"]
    slider.value = 500.0
    assert studio.result.ellipse["a"] / low == pytest.approx(1.25, rel=5e-3)


def test_the_actuator_force_mark_flips_at_the_supply_limit(studio, reference_machine):
    """2 F0 <= p_supply A on the actuators' bore: F0 = 377 N at 6 bar gauge on Ø40."""
    bore = next(leg.bore for leg in reference_machine.legs if leg.is_actuator)
    limit = reference_machine.pneumatics.supply_pressure * math.pi * bore**2 / 4 / 2
    slider = studio.controls["force_amplitude"]
    slider.value = 0.99 * limit
    assert studio.result.feasibility["actuator_force"] is True
    slider.value = 1.01 * limit
    assert studio.result.feasibility["actuator_force"] is False
    assert "✗ actuator_force" in "".join(mark.value for mark in studio.marks.children)


def test_raising_the_deck_end_slows_the_flow_toward_it(studio):
    slider = studio.controls["deck_inclination"]
    velocities = []
    for degrees in (0.0, 3.0, 6.0):
        slider.value = degrees
        velocities.append(studio.result.velocities)
    slider.value = 0.0
    assert np.all(velocities[1] < velocities[0]) and np.all(velocities[2] < velocities[1])


def test_the_outputs_are_drawn_and_the_hexapod_loads():
    study = DesignStudy("hexapod", points=2)  # the spatial particle model takes about a second a point
    result = study.evaluate({"force_amplitude": 600.0})
    assert not result.error and result.ellipse["a"] >= result.ellipse["b"] > 0
    assert len(result.positions) == 2 and set(result.feasibility) >= {"strokes", "actuator_force"}
    from pneuvib.viewer.design_studio import study_figure

    assert len(study_figure(result).axes) == 3


def test_an_unstable_setting_says_so_instead_of_drawing():
    study = DesignStudy("reference")
    result = study.evaluate({"stiffness": 0.001})  # 1 N/m supports
    assert "unstable" in result.error and result.ellipse == {}


def test_a_machine_file_is_a_choice_of_its_own():
    from pneuvib.machine import reference_machine_path

    path = str(reference_machine_path())
    studio = DesignStudio(path, viewer=False)
    assert studio.machine_choice.value == path and studio.machine_choice.options[:2] == ("reference", "hexapod")
    assert not studio.result.error
