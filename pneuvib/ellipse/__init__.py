"""The CM ellipse, first harmonics and one period of the platform's motion: value types that every stage may import."""

from pneuvib.ellipse.ellipse import ELLIPSE_OUTPUTS, LENGTH_OUTPUTS, REPORTED_OUTPUTS, Ellipse, paper_axes, principal_axes
from pneuvib.ellipse.harmonics import first_harmonic
from pneuvib.ellipse.platform_period import PlatformPeriod

__all__ = [
    "ELLIPSE_OUTPUTS",
    "LENGTH_OUTPUTS",
    "PlatformPeriod",
    "Ellipse",
    "REPORTED_OUTPUTS",
    "first_harmonic",
    "paper_axes",
    "principal_axes",
]
