"""Plots (matplotlib Figures, imported when a plot is made)."""

from pneuvib.plotting.ellipse_plot import plot_steady_state, steady_state_figure
from pneuvib.plotting.pneumatics_plot import plot_pneumatics, pneumatics_figure
from pneuvib.plotting.kinematics_plot import kinematics_figure, plot_kinematics, plot_workspace, workspace_figure

__all__ = [
    "kinematics_figure",
    "plot_kinematics",
    "plot_pneumatics",
    "plot_steady_state",
    "plot_workspace",
    "pneumatics_figure",
    "steady_state_figure",
    "workspace_figure",
]
