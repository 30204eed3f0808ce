"""pneuvib: design toolkit for pneumatically actuated vibratory machines.

The data flow, one subpackage per stage (imports only point down it):

    machine (description, design parameters) → urdf (generator, loop closures)
    → model (Pinocchio tree + closures, pose chart) → forces (the one leg-force
    law, with pneumatics below it) → dynamics (full chain, reduced) →
    simulation (time integration) and linear (the linearised machine) →
    steady_state (time, periodic, linear, one dispatcher) → optimisation and
    sweep → plotting, viewer, export and cli. ``ellipse`` holds the value
    types every stage may import.

Coordinates everywhere: world frame z up, SI units. A planar machine's
platform moves in the vertical x–z plane (the paper's Oy is our z); a spatial
machine's in all six directions.

``import pneuvib`` imports nothing heavy (not even numpy): each name below
loads on first use, so that the command line can catch an interrupt from its
first moment.
"""

__version__ = "0.2.0"

_LAZY = {
    "Machine": "pneuvib.machine",
    "load_machine": "pneuvib.machine",
    "PneuvibError": "pneuvib.exceptions",
    "SteadyState": "pneuvib.steady_state.steady_motion",
    "simulate_machine": "pneuvib.steady_state.time_domain",
    "steady_state_of": "pneuvib.steady_state.methods",
}

__all__ = [*_LAZY, "__version__"]


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'pneuvib' has no attribute {name!r}")
