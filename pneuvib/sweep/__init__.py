"""Design sweeps: grids or Latin hypercubes of machines, evaluated on Dask, stored as Parquet."""

from pneuvib.sweep.design_evaluation import OUTPUTS, evaluate_designs
from pneuvib.sweep.design_points import GridAxis, design_points
from pneuvib.sweep.result_store import ResultStore
from pneuvib.sweep.sweep_definition import METHOD_OPTIONS, METHODS, SweepDefinition, design_key
from pneuvib.sweep.sweep_runner import SweepSummary, run_sweep

__all__ = [
    "GridAxis",
    "METHODS",
    "METHOD_OPTIONS",
    "OUTPUTS",
    "ResultStore",
    "SweepDefinition",
    "SweepSummary",
    "design_key",
    "design_points",
    "evaluate_designs",
    "run_sweep",
]
