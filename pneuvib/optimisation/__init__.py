"""Design optimisation on the periodic steady state (CasADi + IPOPT): the paper, target, convey and screen problems, and grid checks."""

from pneuvib.optimisation.conveying_goal import ConveyingGoal
from pneuvib.optimisation.design_problem import DESIGN_VARIABLES, OBJECTIVES, DesignProblem
from pneuvib.optimisation.design_result import ConveyResult, DesignResult, PaperResult, ScreenDesignResult, Target, TargetResult
from pneuvib.optimisation.grid_search import GridResult, grid_search

__all__ = [
    "ConveyResult",
    "ConveyingGoal",
    "DESIGN_VARIABLES",
    "DesignProblem",
    "DesignResult",
    "GridResult",
    "OBJECTIVES",
    "PaperResult",
    "ScreenDesignResult",
    "Target",
    "TargetResult",
    "grid_search",
]
