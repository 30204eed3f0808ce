"""What a viewer plays: magnified, assembled configurations and the CM path.

The machine moves millimetres on a 0.85 m frame, so displacements are
magnified about the centre of oscillation (×50 by default): each pose
becomes centre + M (pose − centre), tilt included, and the legs are solved
again on the loop closures, so every frame is a real assembly of the
machine. World frame z up; the motion is in the x–z plane.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from pneuvib.exceptions import InvalidParameterError
from pneuvib.kinematics.inverse_kinematics import KinematicsResult
from pneuvib.model.machine_model import MachineModel
from pneuvib.steady_state.time_domain import SteadyState

DEFAULT_MAGNIFICATION = 50.0


@dataclass(frozen=True)
class Playback:
    """A sampled motion ready to display.

    Attributes:
        time: Sample times [s], shape (n,).
        configurations: Magnified, assembled configurations, shape (n, nq).
        cm_path: Magnified CM positions (x, z) [m], shape (n, 2).
        ellipse: Magnified ellipse outline (x, z) [m], shape (k, 2), or None.
        magnification: Displacement factor M [-].
        label: What is shown, e.g. "steady state, nominal drive".
    """

    time: np.ndarray
    configurations: np.ndarray
    cm_path: np.ndarray
    ellipse: Optional[np.ndarray]
    magnification: float
    label: str

    @property
    def period(self) -> float:
        """Duration covered by the samples, one sample spacing included [s]."""
        return float(self.time[-1] - self.time[0]) * len(self.time) / max(len(self.time) - 1, 1)

    def caption(self, time_scale: float) -> str:
        """A one-line description of the view."""
        speed = "real time" if time_scale == 1 else f"slowed ×{1 / time_scale:g}"
        return f"pneuvib · {self.label} · displacements ×{self.magnification:g} about the centre of oscillation · {speed}"

    @classmethod
    def from_poses(
        cls,
        machine_model: MachineModel,
        time: np.ndarray,
        poses: np.ndarray,
        *,
        centre: Optional[np.ndarray] = None,
        ellipse: Optional[np.ndarray] = None,
        magnification: float = DEFAULT_MAGNIFICATION,
        label: str = "motion",
    ) -> "Playback":
        """Magnify platform poses (x, z, γ) about ``centre`` (default: their mean) and assemble them.

        Args:
            machine_model: The machine's model.
            time: Sample times [s], shape (n,).
            poses: Platform poses, shape (n, 3).
            centre: Pose (x, z, γ) to magnify about.
            ellipse: Unmagnified outline (x, z) relative to the centre [m], shape (k, 2).
            magnification: M >= 1.
            label: Description for the caption.
        """
        if not magnification >= 1.0:
            raise InvalidParameterError("magnify", magnification, "a number >= 1")
        poses = np.asarray(poses, dtype=float)
        centre = poses.mean(axis=0) if centre is None else np.asarray(centre, dtype=float)
        magnified = centre + magnification * (poses - centre)
        configurations = []
        guess = None
        for pose in magnified:
            guess = machine_model.configuration_at_pose(*pose, guess=guess)
            configurations.append(guess)
        outline = None if ellipse is None else centre[:2] + magnification * np.asarray(ellipse)
        return cls(
            time=np.asarray(time, dtype=float),
            configurations=np.array(configurations),
            cm_path=magnified[:, :2],
            ellipse=outline,
            magnification=magnification,
            label=label,
        )

    @classmethod
    def from_steady_state(
        cls, machine_model: MachineModel, steady_state: SteadyState, *, magnification: float = DEFAULT_MAGNIFICATION, label: str = "steady state"
    ) -> "Playback":
        """The last, steady period of a simulation with its fitted ellipse."""
        period = steady_state.last_period()
        centre = np.r_[steady_state.mean, np.mean(period.platform_pose[:, 2])]
        return cls.from_poses(
            machine_model, period.time, period.platform_pose,
            centre=centre, ellipse=steady_state.ellipse.points(), magnification=magnification, label=label,
        )

    @classmethod
    def from_kinematics(
        cls, machine_model: MachineModel, result: KinematicsResult, *, magnification: float = DEFAULT_MAGNIFICATION, label: str = "prescribed path"
    ) -> "Playback":
        """A prescribed platform motion; the path itself is the outline."""
        poses = result.motion.pose
        centre = poses.mean(axis=0)
        outline = np.vstack([poses[:, :2], poses[:1, :2]]) - centre[:2]
        return cls.from_poses(
            machine_model, result.motion.time, poses, centre=centre, ellipse=outline, magnification=magnification, label=label,
        )
