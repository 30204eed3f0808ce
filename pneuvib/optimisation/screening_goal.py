"""The screen design problem's goal: the screen's capacity, or its efficiency at the feed's rate.

The capacity is the largest feed rate whose undersize recovery keeps a target (0.9 by default),
the efficiency Wills' R_u R_o at the machine's own ``[feed]`` rate (:mod:`pneuvib.deck.screening`).
Either needs the material to cross the deck: every deck point conveys the same way, at
``min_velocity`` or more, the bed at the discharge end no deeper than ``max_discharge_depth``
where it is set, and every point keeps its throw number below the chaos near Γ = 3.3, where its
motion stays periodic and its derivatives exist (a point below Γ = 1 never lands: it makes no
trials at the mesh, which the objective sees).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

from pneuvib.deck.deck_profile import DEFAULT_POINTS
from pneuvib.deck.placement_ensemble import DEFAULT_PLACEMENTS
from pneuvib.deck.screening import DEFAULT_TARGET_RECOVERY
from pneuvib.deck.screening_sensitivity import OBJECTIVES
from pneuvib.exceptions import InputError
from pneuvib.optimisation.conveying_goal import checked_deck

DEFAULT_MIN_VELOCITY = 1e-4  # [m/s] the slowest conveying that counts as crossing the deck (0.1 mm/s)
DISCHARGE_DEPTH_RATIO = 4.0  # the bed at the discharge end at most this × the aperture (the VSMA's rule of thumb)
DEFAULT_THROW_WINDOW = (0.0, 3.0)  # periodic motion everywhere (chaos near 3.3); below Γ = 1 no landings, no trials


@dataclass(frozen=True)
class ScreenGoal:
    """What the screen is designed for.

    Attributes:
        objective: "capacity" (maximise the feed rate at ``target_recovery``) or "efficiency"
            (maximise R_u R_o at the feed's rate).
        target_recovery: The capacity's undersize recovery [-].
        throw_window: (Γ_min, Γ_max) that every deck point's throw number keeps [-].
        points: Deck points N, from end to end.
        placements: Placement phases per deck point.
        min_velocity: Every point conveys at least this fast, the start's way [m/s].
        stratification: σ of the screening model (1: the fines stratify to the mesh).
        max_discharge_depth: The bed's deepest at the discharge end, at the objective's feed rate
            [m]; None sets no limit (the result then says where the bed is deeper than
            ``DISCHARGE_DEPTH_RATIO`` × the aperture, the sizing rule of thumb, the VSMA's for
            material near 1.6 t/m³: a deeper bed screens worse than the kinetic model says).
    """

    objective: str = "capacity"
    target_recovery: float = DEFAULT_TARGET_RECOVERY
    throw_window: tuple[float, float] = DEFAULT_THROW_WINDOW
    points: int = DEFAULT_POINTS
    placements: int = DEFAULT_PLACEMENTS
    min_velocity: float = DEFAULT_MIN_VELOCITY
    stratification: float = 1.0
    max_discharge_depth: Optional[float] = None

    def __post_init__(self):
        if self.objective not in OBJECTIVES:
            raise InputError("objective", self.objective, "one of " + ", ".join(OBJECTIVES))
        if not (isinstance(self.target_recovery, (int, float)) and 0.0 < self.target_recovery < 1.0):
            raise InputError("target_recovery", self.target_recovery, "a fraction in (0, 1)")
        checked_deck(self.throw_window, self.points, self.placements)
        if not (math.isfinite(self.min_velocity) and self.min_velocity > 0.0):
            raise InputError("min_velocity", self.min_velocity, "a speed > 0 [m/s]")
        if not 0.0 <= self.stratification <= 1.0:
            raise InputError("stratification", self.stratification, "a number in [0, 1]")
        if self.max_discharge_depth is not None and not (math.isfinite(self.max_discharge_depth) and self.max_discharge_depth > 0.0):
            raise InputError("max_discharge_depth", self.max_discharge_depth, "a depth > 0 [m]")
