"""The legs' forces: one law of springs, dampers and drive for every dynamics route."""

from pneuvib.forces.leg_force_law import LegForceLaw

__all__ = ["LegForceLaw"]
