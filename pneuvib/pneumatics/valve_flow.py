"""Mass flow through a pneumatic valve, ISO 6358.

    ṁ = C ρ0 p_up sqrt(T0 / T) · ψ,   ψ = 1 for p_down/p_up ≤ b (choked),
    ψ = sqrt(1 − ((p_down/p_up − b)/(1 − b))²) otherwise,

with C the sonic conductance [m³/(s Pa)], b the critical pressure ratio and
ρ0, T0 the standard reference atmosphere (ISO 8778: 1.185 kg/m³, 293.15 K).
Pressures are absolute; flow runs from the higher to the lower pressure.
"""

from __future__ import annotations

import numpy as np

REFERENCE_DENSITY = 1.185  # [kg/m³], ISO 8778
REFERENCE_TEMPERATURE = 293.15  # [K]
GAS_CONSTANT_AIR = 287.0  # [J/(kg K)]


def mass_flow(conductance: float, critical_ratio: float, p_from, p_to, temperature: float):
    """Mass flow from ``p_from`` to ``p_to`` [kg/s]; negative when it runs backwards."""
    p_from, p_to = np.asarray(p_from, dtype=float), np.asarray(p_to, dtype=float)
    upstream = np.maximum(p_from, p_to)
    ratio = np.minimum(p_from, p_to) / upstream
    subsonic = np.sqrt(np.clip(1.0 - ((ratio - critical_ratio) / (1.0 - critical_ratio)) ** 2, 0.0, 1.0))
    psi = np.where(ratio <= critical_ratio, 1.0, subsonic)
    flow = conductance * REFERENCE_DENSITY * upstream * np.sqrt(REFERENCE_TEMPERATURE / temperature) * psi
    return np.where(p_from >= p_to, flow, -flow)
