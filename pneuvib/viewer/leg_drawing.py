"""How a leg is drawn at any length, so that a magnified motion stays assembled.

A leg's URDF visuals are a barrel from the base pivot over ``BARREL_FRACTION``
of the reference length L0 and a rod from ``ROD_START_FRACTION`` of L0 to the
platform pivot; a stroke s longer than their overlap (0.1 L0) would pull the
rod out of the barrel. Drawn here, both stretch with the leg's length
L = L0 + s: the barrel spans [0, 0.55 L] from the base pivot and the rod
[0.45 L, L], so they always overlap by 0.1 L and the rod's tip stays on its
platform pivot. Placements are along the leg's axis (z of the cylinder and
piston frames), in those frames [m].
"""

from __future__ import annotations

from dataclasses import dataclass

from pneuvib.machine.layout import LegLayout


@dataclass(frozen=True)
class LegDrawing:
    """Where a leg's visuals sit at one stroke.

    Attributes:
        scale: Stretch along the leg's axis, L / L0 [-].
        barrel_centre: Barrel centre on the cylinder frame's z axis [m].
        rod_centre: Rod centre on the piston frame's z axis [m].
        head_position: Piston head on the piston frame's z axis [m].
    """

    scale: float
    barrel_centre: float
    rod_centre: float
    head_position: float

    @classmethod
    def at_stroke(cls, leg: LegLayout, stroke: float) -> "LegDrawing":
        """The drawing of ``leg`` at ``stroke`` [m] (leg length minus reference length)."""
        scale = (leg.reference_length + stroke) / leg.reference_length
        rod_start = scale * leg.rod_start - stroke  # in the piston frame, which has slid by the stroke
        return cls(
            scale=scale,
            barrel_centre=scale * leg.barrel_length / 2.0,
            rod_centre=(rod_start + leg.reference_length) / 2.0,
            head_position=rod_start,
        )
