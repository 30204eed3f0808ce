"""Each leg may carry its own spring rate and each actuator its own F0 and phase: against the
hand-written platform model, which reads them from the machine too, and bad combinations."""

from __future__ import annotations

import pytest

from pneuvib.ellipse import Ellipse
from pneuvib.exceptions import InputError
from pneuvib.linear import LinearModel
from pneuvib.machine.design_parameters import nominal_vector
from pneuvib.steady_state import PeriodicOrbit
from reduced_platform_model import ReducedPlatformModel

OWN = {
    "legs.leg1.stiffness": 8e4,
    "legs.leg4.stiffness": 1.25e5,
    "legs.leg2.force_amplitude": 500.0,
    "legs.leg5.force_amplitude": 720.0,
    "legs.leg5.phase": 2.1,
    "legs.leg2.phase": 0.3,
}


def test_own_leg_values_against_the_hand_model(massless_legs_machine):
    machine = massless_legs_machine.with_overrides(OWN)
    expected = Ellipse.from_harmonics(*ReducedPlatformModel(machine).steady_harmonics(periods=12, samples=128))
    periodic = PeriodicOrbit(machine).solve().ellipse
    linear = LinearModel(machine).response().ellipse
    for key in ("xa", "za", "a", "b"):
        assert getattr(periodic, key) == pytest.approx(getattr(expected, key), rel=1e-4), key
        assert getattr(linear, key) == pytest.approx(getattr(expected, key), rel=2e-3), key
    assert periodic.a != pytest.approx(PeriodicOrbit(massless_legs_machine).solve().ellipse.a, rel=1e-2)  # they matter


def test_own_values_equal_to_the_defaults_change_nothing(reference_machine):
    same = reference_machine.with_overrides(
        {"legs.leg2.force_amplitude": 650.0, "legs.leg5.phase": reference_machine.drive.phase_offset, "legs.leg1.stiffness": 1e5}
    )
    p = nominal_vector(reference_machine)
    assert PeriodicOrbit(same).solve(p).ellipse.a == pytest.approx(PeriodicOrbit(reference_machine).solve(p).ellipse.a, rel=1e-12)


def test_the_design_f0_no_longer_moves_an_actuator_with_its_own(reference_machine):
    machine = reference_machine.with_overrides({"legs.leg2.force_amplitude": 400.0, "legs.leg5.force_amplitude": 400.0})
    orbit = PeriodicOrbit(machine)
    assert orbit.solve().sensitivity("a", "force_amplitude") == 0.0
    assert orbit.solve().sensitivity("a", "phase_offset") != 0.0  # leg5 still lags by Δφ


@pytest.mark.parametrize(
    "overrides, key",
    [
        ({"legs.leg1.force_amplitude": 100.0}, "legs.leg1.force_amplitude"),  # a support
        ({"legs.leg3.phase": 1.0}, "legs.leg3.phase"),
        ({"legs.leg1.stiffness": 9e4, "legs.leg1.charge_pressure": 5e5}, "legs.leg1.stiffness"),
        ({"legs.leg2.force_amplitude": -1.0}, "legs.leg2.force_amplitude"),
        ({"legs.leg4.stiffness": 0.0}, "legs.leg4.stiffness"),
    ],
)
def test_bad_leg_values_name_their_key(reference_machine, overrides, key):
    with pytest.raises(InputError) as caught:
        reference_machine.with_overrides(overrides)
    assert caught.value.key == key
