"""A model updated for another geometry equals the model built from that geometry's URDF.

Seeded random changes of pivots, pivot height, bores, masses and plate sizes: the Pinocchio model
that :meth:`MachineModel.with_geometry` updates from the reference machine's has the joint
placements, inertias, frames and loop closures of the one parsed from the new machine's URDF text,
the same RNEA and CRBA at random states, and its reduced dynamics the same accelerations and
Jacobians; a machine of another tree (a leg fewer) is built anew.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from pneuvib.dynamics.reduced_machine_dynamics import ReducedMachineDynamics
from pneuvib.machine.design_parameters import nominal_vector
from pneuvib.model.machine_model import MachineModel


def random_geometry(machine, rng) -> dict:
    legs = {leg.name: leg for leg in machine.legs}
    overrides = {
        "geometry.pivot_height": machine.geometry.pivot_height * rng.uniform(0.8, 1.2),
        "leg_masses.cylinder": rng.uniform(0.2, 0.6),
        "leg_masses.piston": rng.uniform(0.05, 0.2),
        "platform.mass": rng.uniform(10, 16),
        "platform.thickness": rng.uniform(0.01, 0.02),
    }
    for name, leg in legs.items():
        overrides[f"legs.{name}.base_x"] = leg.base_x * rng.uniform(0.7, 1.1)
        overrides[f"legs.{name}.platform_x"] = leg.platform_x * rng.uniform(0.7, 1.05)
        overrides[f"legs.{name}.bore"] = leg.bore * rng.uniform(0.8, 1.5)
    return overrides


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_an_updated_model_is_the_model_of_the_new_geometry(reference_machine, seed):
    rng = np.random.default_rng(seed)
    machine = reference_machine.with_overrides(random_geometry(reference_machine, rng))
    updated, built = MachineModel(reference_machine).with_geometry(machine), MachineModel(machine)
    a, b = updated.model, built.model
    assert list(a.names) == list(b.names) and [f.name for f in a.frames] == [f.name for f in b.frames]
    for i in range(b.njoints):
        assert np.allclose(a.jointPlacements[i].homogeneous, b.jointPlacements[i].homogeneous, atol=1e-14)
        assert np.allclose(a.inertias[i].toDynamicParameters(), b.inertias[i].toDynamicParameters(), atol=1e-14)
    for fa, fb in zip(a.frames, b.frames):
        assert fa.parentJoint == fb.parentJoint and np.allclose(fa.placement.homogeneous, fb.placement.homogeneous, atol=1e-14)
    for ca, cb in zip(updated.chain.constraint_models, built.chain.constraint_models):
        assert (ca.joint1_id, ca.joint2_id) == (cb.joint1_id, cb.joint2_id)
        assert np.allclose(ca.joint1_placement.homogeneous, cb.joint1_placement.homogeneous, atol=1e-14)
        assert np.allclose(ca.joint2_placement.homogeneous, cb.joint2_placement.homogeneous, atol=1e-14)
    data_a, data_b = a.createData(), b.createData()
    for _ in range(3):
        q = pin.integrate(b, pin.neutral(b), 0.3 * rng.normal(size=b.nv))
        v, acceleration = rng.normal(size=b.nv), rng.normal(size=b.nv)
        assert np.allclose(pin.rnea(a, data_a, q, v, acceleration), pin.rnea(b, data_b, q, v, acceleration), atol=1e-12)
        assert np.allclose(pin.crba(a, data_a, q), pin.crba(b, data_b, q), atol=1e-12)
    assert updated.chain.visual_model.ngeoms == built.chain.visual_model.ngeoms  # its geometry, written when asked for
    p = nominal_vector(machine)
    reduced_a, reduced_b = ReducedMachineDynamics(reference_machine).with_geometry(machine), ReducedMachineDynamics(machine)
    pose, rate = reduced_b.reference_pose + [1e-3, -2e-3, 3e-3], np.array([0.01, -0.02, 0.1])
    ra, rb = (np.asarray(reduced.function(np.r_[pose, rate], 0.01, p)).ravel() for reduced in (reduced_a, reduced_b))
    assert np.allclose(ra, rb, rtol=1e-12, atol=1e-10)


def test_another_tree_is_built_anew(reference_machine):
    data = reference_machine.to_dict()
    data["legs"] = data["legs"][:-1]  # five legs
    from pneuvib.machine.machine_file import machine_from_dict

    fewer = machine_from_dict(data)
    model = MachineModel(reference_machine).with_geometry(fewer)
    assert model.model.njoints == MachineModel(fewer).model.njoints and len(model.legs) == 5
