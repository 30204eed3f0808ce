"""The machine loaded by its bed, co-simulated: DEM and the periodic orbit exchanged period by period.

A fixed point on the periodic orbit. The empty machine's orbit moves the deck; DEM (:func:`dem_bed`, cells or a strip)
gives the bed's load on the deck; its mean and first harmonic, as generalised forces on the
platform's coordinates (:meth:`DemProfile.platform_wrench`), load the orbit's collocation
(:meth:`PeriodicOrbit.solve`'s ``external``); the loaded orbit moves the deck again, and so on
until the ellipse holds to ``tolerance``. Beside it stands the added-mass estimate: the same bed as
a rigid lump on the platform (a ``[load]`` of its mass at its centre, each cell weighted by its
share of time in contact with the deck, as ``screen --loaded`` takes it). The difference between
the two is what the bed's flights and impacts do that a lump does not: a bed in flight carries no
load, and its landings load the deck in pulses whose first harmonic is not the lump's inertia.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from pneuvib.dem.dem_engine import DemEngine
from pneuvib.dem.dem_bed import DemBed, dem_bed
from pneuvib.exceptions import InputError
from pneuvib.machine.parameters import Load
from pneuvib.model.mobility import moves_in_plane
from pneuvib.steady_state.periodic_orbit import PeriodicOrbit, PeriodicSteadyState

COUPLING_TOLERANCE = 1e-3  # the ellipse's semi-axes hold to this share between exchanges
COUPLING_EXCHANGES = 6


@dataclass(frozen=True)
class CoupledOrbit:
    """The empty and the loaded machine.

    Attributes:
        empty: The empty machine's periodic orbit.
        coupled: The orbit loaded by the bed's DEM load, at the fixed point.
        added_mass: The orbit with the bed as a rigid lump on the platform, or None (no bed).
        profile: The last DEM bed (cells or strip), on the coupled orbit's deck.
        exchanges: DEM runs and orbit solves exchanged.
        changes: The ellipse's largest relative change at each exchange [-].
        settled: The last exchange moved the ellipse by at most ``COUPLING_TOLERANCE``; else the
            DEM's own scatter (a bed's load over a finite run) is larger, and the coupled ellipse is
            known to about the last change.
        tilt_axis: (index, sign) of the tilt about −y among the orbit's coordinates (its chart's).
    """

    empty: PeriodicSteadyState
    coupled: PeriodicSteadyState
    added_mass: Optional[PeriodicSteadyState]
    profile: DemBed
    exchanges: int
    changes: tuple[float, ...]
    settled: bool
    tilt_axis: tuple

    def mean_tilt(self, state: PeriodicSteadyState) -> float:
        """``state``'s mean tilt about −y [rad] (positive lifts the +x end)."""
        index, sign = self.tilt_axis
        return 0.0 if index is None else float(sign * state.samples[:, index].mean())  # a held tilt is none


def external_load(profile: DemBed, orbit: PeriodicOrbit, state: PeriodicSteadyState, scale: float = 1.0) -> np.ndarray:
    """The bed's load at the orbit's sample phases as generalised forces on the chart's coordinates
    at ``state``'s poses (:meth:`~pneuvib.model.pose_chart.PoseChart.generalised_forces`), times
    ``scale``; shape (samples, n)."""
    mean, first = profile.platform_wrench()
    wrenches = mean[None, :] + np.real(first[None, :] * np.exp(1j * orbit.theta)[:, None])
    return scale * orbit.dynamics.chart.generalised_forces(state.samples, wrenches)


def added_mass_machine(machine, profile: DemBed, period):
    """The machine with the DEM bed as a rigid lump: its lumps along the deck (cells or bins), each
    weighted by the particle model's share of time in contact there on the deck of ``period``, at
    the bed's mid-depth; None for a bed with no lumps, or a deck that moves out of the x–z plane
    (whose shares along the centre line the plane's particle model does not give)."""
    if not moves_in_plane(machine):
        return None
    from pneuvib.deck.deck_motion import deck_motion
    from pneuvib.deck.particle_model import ParticleModel
    from pneuvib.deck.placement_ensemble import placement_ensemble
    from pneuvib.dem.dem_profile import dem_material

    lumps = profile.bed_lumps()
    if not lumps:
        return None
    material = dem_material(machine)
    model = ParticleModel(material.friction, material.restitution)
    points = deck_motion(machine, period, np.array([s for s, _, _ in lumps]))
    masses, xs, zs = [], [], []
    for (position, mass, depth), point in zip(lumps, points):
        masses.append(mass * (1.0 - placement_ensemble(model, point.harmonics).flight_fraction))
        beta, lift = machine.deck.inclination, 0.5 * depth
        xs.append(position * math.cos(beta) - lift * math.sin(beta))
        zs.append(machine.deck_height + position * math.sin(beta) + lift * math.cos(beta))
    load = Load.lumped(masses, xs, zs)
    return None if load is None else machine.with_overrides(load.overrides())


def coupled_orbit(
    machine,
    engine: DemEngine,
    *,
    geometry: str = "cells",
    load_scale: float = 1.0,
    progress=None,
    **options,
) -> CoupledOrbit:
    """The machine loaded by its bed by DEM, exchanged to a fixed point on the periodic orbit; the bed
    on ``geometry``'s cells or strip with its ``options`` (as :func:`dem_bed`), its load times
    ``load_scale`` (1: the bed as simulated; toward 0 the empty machine).

    A machine whose deck moves out of the x–z plane has no added-mass estimate.

    Raises:
        InputError: ``load_scale`` < 0.
    """
    if not (math.isfinite(load_scale) and load_scale >= 0.0):
        raise InputError("load_scale", load_scale, "a finite number >= 0")
    orbit = PeriodicOrbit(machine)
    empty = state = orbit.solve()
    changes = []
    for exchange in range(1, COUPLING_EXCHANGES + 1):
        profile = dem_bed(machine, state.period, engine, geometry=geometry, progress=progress, **options)
        if profile.partial:
            break
        loaded = orbit.solve(guess=state.state, external=external_load(profile, orbit, state, load_scale))
        change = max(abs(loaded.ellipse.a / state.ellipse.a - 1.0), abs(loaded.ellipse.b / state.ellipse.b - 1.0))
        changes.append(float(change))
        state = loaded
        if change <= COUPLING_TOLERANCE:
            break
    lump = added_mass_machine(machine, profile, state.period) if load_scale == 1.0 else None
    added = None if lump is None else PeriodicOrbit(lump).solve()
    settled = bool(changes) and changes[-1] <= COUPLING_TOLERANCE
    return CoupledOrbit(empty, state, added, profile, len(changes), tuple(changes), settled, orbit.dynamics.chart.tilt_axis)
