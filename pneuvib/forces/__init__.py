"""The legs' forces: one law of springs, dampers and drive for every dynamics route."""

from pneuvib.forces.leg_force_law import LawSamples, LegForceLaw

__all__ = ["LawSamples", "LegForceLaw"]
