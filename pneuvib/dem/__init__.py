"""The bed of material by the discrete element method, on an existing engine (LIGGGHTS).

:mod:`dem_engine` holds the engine-independent requests (a deck point's cell, a strip of the deck),
their results and the engine's base class; :mod:`deck_meshes` the deck's surfaces as STL;
:mod:`liggghts_cell` and :mod:`liggghts_strip` write them as LIGGGHTS inputs and
:mod:`liggghts_engine` runs them; :mod:`dem_profile` runs the cells along a deck and
:mod:`dem_strip` a strip, :mod:`dem_bed` either; :mod:`coupling` loads the machine with the bed.
"""
