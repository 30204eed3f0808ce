"""pneuvib: design toolkit for pneumatically actuated vibratory machines.

The data flow, one subpackage per stage (imports only point down it):

    machine (description, design parameters) → urdf (generator, loop closures)
    → model (Pinocchio tree + closures, pose chart) → forces (the one leg-force
    law, with pneumatics below it) → dynamics (full chain, reduced) →
    simulation (time integration) and linear (the linearised machine) →
    steady_state (time, periodic, linear, one dispatcher) → optimisation and
    sweep → plotting, viewer, export and cli. ``ellipse`` holds the value
    types every stage may import.

Coordinates everywhere: world frame z up; the mechanism moves in the vertical
x–z plane (the paper's Oy is our z). Units are SI.

``import pneuvib`` stays light (no Pinocchio, CasADi or meshcat): the
simulation entry points load on first use.
"""

from pneuvib.exceptions import PneuvibError
from pneuvib.machine import Machine, load_machine

__version__ = "0.2.0"

__all__ = ["Machine", "PneuvibError", "SteadyState", "load_machine", "simulate_machine", "__version__"]


def __getattr__(name: str):
    if name in ("SteadyState", "simulate_machine"):
        from pneuvib.steady_state import time_domain

        return getattr(time_domain, name)
    raise AttributeError(f"module 'pneuvib' has no attribute {name!r}")
