"""Design optimisation on the periodic steady state (CasADi + IPOPT), and grid checks."""

from pneuvib.optimisation.design_problem import DESIGN_VARIABLES, OBJECTIVES, DesignProblem, DesignResult, Target
from pneuvib.optimisation.grid_search import GridResult, grid_search

__all__ = ["DESIGN_VARIABLES", "DesignProblem", "DesignResult", "GridResult", "OBJECTIVES", "Target", "grid_search"]
