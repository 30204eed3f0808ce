"""Whether the hardware can do what a steady state asks: strokes, supply, clearance, geometry, resonance, foundation loads."""

from pneuvib.feasibility.feasibility_report import RESONANCE_MARGIN, Check, FeasibilityReport, feasibility_report, foundation_loads

__all__ = ["Check", "FeasibilityReport", "RESONANCE_MARGIN", "feasibility_report", "foundation_loads"]
