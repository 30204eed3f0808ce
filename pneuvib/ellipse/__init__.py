"""The CM ellipse and first harmonics: value types that every stage may import."""

from pneuvib.ellipse.ellipse import ELLIPSE_OUTPUTS, LENGTH_OUTPUTS, REPORTED_OUTPUTS, Ellipse, paper_axes, principal_axes
from pneuvib.ellipse.harmonics import first_harmonic

__all__ = ["ELLIPSE_OUTPUTS", "LENGTH_OUTPUTS", "Ellipse", "REPORTED_OUTPUTS", "first_harmonic", "paper_axes", "principal_axes"]
