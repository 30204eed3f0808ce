"""The bed of material by the discrete element method, on an existing engine (LIGGGHTS).

:mod:`dem_engine` holds the engine-independent cell and result types and the base class,
:mod:`liggghts_engine` the LIGGGHTS backend, and :mod:`dem_profile` runs the cells along a deck.
"""
