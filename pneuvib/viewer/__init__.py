"""Viewers: play a machine's motion (base class, one module per backend)."""

from pneuvib.viewer.base_viewer import BaseViewer
from pneuvib.viewer.meshcat_viewer import MeshcatViewer
from pneuvib.viewer.playback import DEFAULT_MAGNIFICATION, Playback

__all__ = ["BaseViewer", "DEFAULT_MAGNIFICATION", "MeshcatViewer", "Playback"]
