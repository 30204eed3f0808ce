"""pneuvib: design toolkit for pneumatically actuated vibratory machines.

The data flow, one subpackage per stage:

    machine (description) → urdf (generator, loop closures) → model (Pinocchio
    tree + closures) → dynamics (leg forces, constraint dynamics) → simulation
    (time integration) → steady_state (harmonics, ellipse)

Coordinates everywhere: world frame z up; the mechanism moves in the vertical
x–z plane (the paper's Oy is our z). Units are SI.
"""

from pneuvib.exceptions import PneuvibError
from pneuvib.machine import Machine, load_machine
from pneuvib.steady_state import SteadyState, simulate_machine

__version__ = "0.1.0"

__all__ = ["Machine", "PneuvibError", "SteadyState", "load_machine", "simulate_machine", "__version__"]
