"""Design sweeps: grids or Latin hypercubes of machines, evaluated on Dask, stored as Parquet."""

from pneuvib.sweep.design_evaluation import METHODS, OUTPUTS, evaluate_designs
from pneuvib.sweep.design_points import GridAxis, design_points
from pneuvib.sweep.result_store import ResultStore
from pneuvib.sweep.sweep_runner import SweepSummary, run_sweep

__all__ = ["GridAxis", "METHODS", "OUTPUTS", "ResultStore", "SweepSummary", "design_points", "evaluate_designs", "run_sweep"]
