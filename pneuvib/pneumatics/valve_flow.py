"""Mass flow through a pneumatic valve, ISO 6358.

    ṁ = C ρ0 p_up sqrt(T0 / T) · ψ,   ψ = 1 for p_down/p_up ≤ b (choked),
    ψ = sqrt(1 − ((p_down/p_up − b)/(1 − b))²) otherwise,

with C the sonic conductance [m³/(s Pa)], b the critical pressure ratio and
ρ0, T0 the standard reference atmosphere (ISO 8778: 1.185 kg/m³, 293.15 K).
Pressures are absolute; flow runs from the higher to the lower pressure.

The law is written once for numbers (numpy arrays) and CasADi symbols alike
(:func:`operations`), so that the full chain's time simulation and the compiled
dynamics integrate the same air.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

REFERENCE_DENSITY = 1.185  # [kg/m³], ISO 8778
REFERENCE_TEMPERATURE = 293.15  # [K]
GAS_CONSTANT_AIR = 287.0  # [J/(kg K)]
ROOT_FLOOR = 1e-30  # ψ² is kept above this before its root, so that its derivative stays finite where ψ → 0

_NUMPY = SimpleNamespace(maximum=np.maximum, minimum=np.minimum, sqrt=np.sqrt, where=np.where, abs=np.abs)


def operations(*values) -> SimpleNamespace:
    """The elementwise maximum, minimum, sqrt, where (a branch by a condition) and abs of numpy, or of
    CasADi when any of ``values`` is a CasADi symbol or matrix."""
    import sys

    casadi = sys.modules.get("casadi")
    if casadi is not None and any(isinstance(value, (casadi.SX, casadi.MX, casadi.DM)) for value in values):
        return SimpleNamespace(maximum=casadi.fmax, minimum=casadi.fmin, sqrt=casadi.sqrt, where=casadi.if_else, abs=casadi.fabs)
    return _NUMPY


def mass_flow(conductance: float, critical_ratio: float, p_from, p_to, temperature: float):
    """Mass flow from ``p_from`` to ``p_to`` [kg/s]; negative when it runs backwards (numbers or CasADi symbols)."""
    ops = operations(p_from, p_to, conductance, critical_ratio, temperature)
    if ops is _NUMPY:
        p_from, p_to = np.asarray(p_from, dtype=float), np.asarray(p_to, dtype=float)
    upstream = ops.maximum(p_from, p_to)
    ratio = ops.minimum(p_from, p_to) / upstream
    subsonic = ops.sqrt(ops.maximum(1.0 - ((ratio - critical_ratio) / (1.0 - critical_ratio)) ** 2, ROOT_FLOOR))
    psi = ops.where(ratio <= critical_ratio, 1.0, subsonic)
    flow = conductance * REFERENCE_DENSITY * upstream * ops.sqrt(REFERENCE_TEMPERATURE / temperature) * psi
    return ops.where(p_from >= p_to, flow, -flow)
