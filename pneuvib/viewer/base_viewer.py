"""What every viewer backend offers; :mod:`pneuvib.viewer.meshcat_viewer` is the meshcat one.

World frame z up; the machine moves in the x–z plane. Lines and markers are
drawn just in front of the platform (towards −y), where a front view shows
them.
"""

from __future__ import annotations

import abc

import numpy as np

from pneuvib.model.machine_model import MachineModel
from pneuvib.viewer.playback import Playback

CM_PATH_COLOUR = (0.85, 0.10, 0.10, 1.0)
ELLIPSE_COLOUR = (0.10, 0.10, 0.10, 1.0)
DEFAULT_TIME_SCALE = 1.0 / 20.0


class BaseViewer(abc.ABC):
    """Shows a machine model, its configurations and its motion.

    Args:
        machine_model: The machine to show.
    """

    def __init__(self, machine_model: MachineModel):
        self.machine_model = machine_model
        self.front_y = -(machine_model.machine.platform.width / 2.0 + 0.02)  # [m], in front of the platform

    @abc.abstractmethod
    def display(self, q: np.ndarray) -> None:
        """Place every body at configuration ``q``."""

    @abc.abstractmethod
    def draw_polyline(self, name: str, points: np.ndarray, rgba, *, closed: bool = False) -> None:
        """Draw a line through world points [m], shape (n, 3)."""

    @abc.abstractmethod
    def set_caption(self, text: str) -> None:
        """Show a caption in the scene."""

    @abc.abstractmethod
    def animate(self, playback: Playback, *, time_scale: float, repetitions: int) -> None:
        """Play the configurations (``time_scale`` < 1 slows down)."""

    @abc.abstractmethod
    def close(self) -> None:
        """Release the backend (servers, windows)."""

    def in_front(self, points_xz: np.ndarray) -> np.ndarray:
        """(x, z) points [m] → world points in front of the platform, shape (n, 3)."""
        points_xz = np.asarray(points_xz, dtype=float)
        return np.column_stack([points_xz[:, 0], np.full(len(points_xz), self.front_y), points_xz[:, 1]])

    def show(self, playback: Playback, *, time_scale: float = DEFAULT_TIME_SCALE, repetitions: int = 1000) -> None:
        """Show a playback: first frame, CM path, ellipse, caption and the animation."""
        self.display(playback.configurations[0])
        self.draw_polyline("cm_path", self.in_front(playback.cm_path), CM_PATH_COLOUR, closed=True)
        if playback.ellipse is not None:
            self.draw_polyline("ellipse", self.in_front(playback.ellipse), ELLIPSE_COLOUR, closed=True)
        self.set_caption(playback.caption(time_scale))
        self.animate(playback, time_scale=time_scale, repetitions=repetitions)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False
