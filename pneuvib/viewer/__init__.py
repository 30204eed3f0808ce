"""Viewers: play a machine's motion (meshcat, the one backend; a backend per module when there are more)."""

from pneuvib.viewer.meshcat_viewer import MeshcatViewer
from pneuvib.viewer.playback import DEFAULT_MAGNIFICATION, Playback

__all__ = ["DEFAULT_MAGNIFICATION", "MeshcatViewer", "Playback"]
