"""The linearised machine: static equilibrium, modes, first-harmonic response."""

from pneuvib.linear.linear_model import VALIDATED_STROKE_AMPLITUDE, DampedMode, LinearModel, LinearResponse, Modes, within_validated_range

__all__ = ["DampedMode", "LinearModel", "LinearResponse", "Modes", "VALIDATED_STROKE_AMPLITUDE", "within_validated_range"]
