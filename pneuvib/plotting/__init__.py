"""Plots (matplotlib, imported when a plot is made)."""

from pneuvib.plotting.ellipse_plot import plot_steady_state

__all__ = ["plot_steady_state"]
