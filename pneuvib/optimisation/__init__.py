"""Design optimisation on the periodic steady state (CasADi + IPOPT): the paper, target and convey problems, and grid checks."""

from pneuvib.optimisation.conveying_goal import ConveyingGoal
from pneuvib.optimisation.design_problem import DESIGN_VARIABLES, OBJECTIVES, DesignProblem, DesignResult, Target
from pneuvib.optimisation.grid_search import GridResult, grid_search

__all__ = ["ConveyingGoal", "DESIGN_VARIABLES", "DesignProblem", "DesignResult", "GridResult", "OBJECTIVES", "Target", "grid_search"]
