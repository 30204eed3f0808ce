"""The bed by DEM on either geometry: periodic cells at deck points, or a strip of the deck.

Both results answer the same questions: the conveying velocity and depth along the deck
(``positions``, ``velocities``, ``depths``), the passage per size class, the load on the deck and
on the platform (``deck_load``, ``platform_wrench``), the bed as lumps on the deck (``bed_lumps``)
and whether the run was cut short (``partial``).
"""

from __future__ import annotations

from typing import Optional, Union

from pneuvib.dem.dem_engine import DemEngine
from pneuvib.dem.dem_profile import DemProfile, dem_profile
from pneuvib.dem.dem_strip import StripProfile, dem_strip
from pneuvib.ellipse.platform_period import PlatformPeriod
from pneuvib.exceptions import InputError
from pneuvib.progress import ProgressCallback

GEOMETRIES = ("cells", "strip")
DemBed = Union[DemProfile, StripProfile]


def dem_bed(
    machine, period: PlatformPeriod, engine: DemEngine, *, geometry: str = "cells", progress: Optional[ProgressCallback] = None, **options
) -> DemBed:
    """The bed on the deck of the machine's steady ``period`` by DEM: ``geometry`` "cells"
    (:func:`~pneuvib.dem.dem_profile.dem_profile`, its ``options``) or "strip"
    (:func:`~pneuvib.dem.dem_strip.dem_strip`, its ``options``).

    Raises:
        InputError: An unknown geometry, or an option the geometry does not take.
    """
    if geometry not in GEOMETRIES:
        raise InputError("geometry", geometry, "one of " + ", ".join(GEOMETRIES))
    taken = {"cells": ("particles", "duration", "window", "points", "cell"), "strip": STRIP_OPTIONS}[geometry]
    for key, value in options.items():
        if value is not None and key not in taken:
            raise InputError(key, value, f"an option of geometry {geometry}: " + ", ".join(taken))
    chosen = {key: value for key, value in options.items() if value is not None}
    if geometry == "cells":
        return dem_profile(machine, period, engine, progress=progress, **chosen)
    return dem_strip(machine, period, engine, progress=progress, **chosen)


STRIP_OPTIONS = ("fill", "particles", "duration", "window", "points", "width", "feed_end", "frames")
