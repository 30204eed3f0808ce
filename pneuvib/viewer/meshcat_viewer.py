"""The meshcat backend: Pinocchio's MeshcatVisualizer on a loopback meshcat server.

The viewer starts its own server process on 127.0.0.1 and stops it in
:meth:`MeshcatViewer.close` (also on ``with`` exit and at interpreter exit),
so no server outlives it. :meth:`MeshcatViewer.save` writes a
self-contained HTML page, animation included, that opens offline;
:meth:`MeshcatViewer.embed` shows the same page inline in a notebook.
"""

from __future__ import annotations

import atexit
import contextlib
import html
import io
import textwrap
from pathlib import Path
from typing import Union

import numpy as np

from pneuvib.atomic_file import atomic_path
from pneuvib.exceptions import InputError
from pneuvib.model.machine_model import MachineModel
from pneuvib.urdf.machine_urdf import leg_link_names
from pneuvib.viewer.leg_drawing import LegDrawing
from pneuvib.viewer.loopback_meshcat_server import LoopbackServer
from pneuvib.viewer.playback import Playback

ROOT = "pneuvib"
CM_PATH_COLOUR = (0.85, 0.10, 0.10, 1.0)
ELLIPSE_COLOUR = (0.10, 0.10, 0.10, 1.0)
DEFAULT_TIME_SCALE = 1.0 / 20.0
PARTICLE_RADIUS = 0.006  # [m], drawn on the deck's surface (not to scale: a particle is ~2 mm)
PARTICLE_COLOUR = (0.55, 0.35, 0.15, 1.0)
CAMERA_OFFSET = np.array([0.25, -1.05, 0.2])  # [m] from the target, world axes: a front view from slightly right and above


def _import_meshcat():
    try:
        import meshcat
        import meshcat.animation
        import meshcat.geometry
        import meshcat.transformations
    except ImportError:
        raise InputError.not_installed("meshcat", "pip install meshcat") from None
    return meshcat


def _hex(rgba) -> int:
    r, g, b = (int(round(255 * c)) for c in rgba[:3])
    return (r << 16) + (g << 8) + b


class MeshcatViewer:
    """The machine in meshcat: its configurations, motion, CM path and ellipse.

    World frame z up; a planar machine moves in the x–z plane, and its lines and
    markers are drawn just in front of the platform (towards −y), where a front
    view shows them; a spatial machine's are drawn in 3-D where they are.

    Args:
        machine_model: The machine to show (:class:`~pneuvib.model.machine_model.MachineModel`,
            or a spatial machine's :class:`~pneuvib.model.spatial_machine_model.SpatialMachineModel`).
    """

    def __init__(self, machine_model: MachineModel):
        self.machine_model = machine_model
        self.front_y = -(machine_model.machine.platform.width / 2.0 + 0.02)  # [m], in front of the platform
        meshcat = _import_meshcat()
        from pinocchio.visualize import MeshcatVisualizer

        self._meshcat = meshcat
        self.server = LoopbackServer.start()
        atexit.register(self.server.stop)
        try:
            with contextlib.redirect_stdout(io.StringIO()):
                self.visualizer = meshcat.Visualizer(zmq_url=self.server.zmq_url)
            chain = machine_model.chain
            visuals = chain.visual_model.copy()  # its leg visuals stretch with the legs (see display)
            self._pinocchio = MeshcatVisualizer(chain.model, chain.collision_model, visuals)
            self._leg_visuals = [
                (leg, joints.slide_q, [visuals.getGeometryId(name) for name in _leg_visual_names(leg.name)])
                for leg, joints in zip(machine_model.layout.legs, machine_model.legs)
            ]
            self._pinocchio.initViewer(viewer=self.visualizer)
            self._pinocchio.loadViewerModel(rootNodeName=ROOT)
            self._set_scene()
        except BaseException:
            self.close()
            raise

    @property
    def url(self) -> str:
        """The live viewer's address (127.0.0.1)."""
        return self.server.web_url

    def in_front(self, points_xz: np.ndarray) -> np.ndarray:
        """(x, z) points [m] → world points in front of the platform, shape (n, 3); (x, y, z) points,
        a spatial machine's, stay where they are."""
        points_xz = np.asarray(points_xz, dtype=float)
        if points_xz.shape[1] == 3:
            return points_xz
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

    def display(self, q: np.ndarray) -> None:
        """Place every body at configuration ``q``."""
        self._stretch_legs(q)
        self._pinocchio.display(q)

    def _stretch_legs(self, q: np.ndarray) -> None:
        """Barrels and rods drawn between the pivots at any stroke (:class:`LegDrawing`)."""
        import pinocchio as pin

        objects = self._pinocchio.visual_model.geometryObjects
        for leg, slide, (barrel, rod, head) in self._leg_visuals:
            drawing = LegDrawing.at_stroke(leg, float(q[slide]))
            for index, centre, scale in (
                (barrel, drawing.barrel_centre, drawing.scale),
                (rod, drawing.rod_centre, drawing.scale),
                (head, drawing.head_position, 1.0),
            ):
                placement = objects[index].placement
                objects[index].placement = pin.SE3(placement.rotation, np.array([0.0, 0.0, centre]))
                objects[index].meshScale = np.array([1.0, 1.0, scale])

    def draw_polyline(self, name: str, points: np.ndarray, rgba, *, closed: bool = False) -> None:
        """Draw a line through world points [m], shape (n, 3)."""
        g = self._meshcat.geometry
        kind = g.LineLoop if closed else g.Line
        line = kind(g.PointsGeometry(np.asarray(points, dtype=np.float32).T), g.LineBasicMaterial(color=_hex(rgba), linewidth=2))
        self.visualizer[f"overlay/{name}"].set_object(line)

    def set_caption(self, text: str) -> None:
        """Show a caption in the scene."""
        g, tf = self._meshcat.geometry, self._meshcat.transformations
        width, height = 0.9, 0.08  # [m]
        texture = g.ImageTexture(image=g.PngImage(_caption_png(text, width / height)))
        plate = g.Box([width, 0.001, height])
        self.visualizer["overlay/caption"].set_object(plate, g.MeshBasicMaterial(map=texture))
        top = self.machine_model.layout.platform_origin_in_world[2] + 0.2
        self.visualizer["overlay/caption"].set_transform(tf.translation_matrix([0.0, self.front_y, top]))

    def animate(self, playback: Playback, *, time_scale: float, repetitions: int) -> None:
        """Play the configurations (``time_scale`` < 1 slows down)."""
        animation_module, tf, g = self._meshcat.animation, self._meshcat.transformations, self._meshcat.geometry
        spacing = playback.period / len(playback.time)  # [s] machine time between samples
        frame_rate = time_scale / spacing
        animation = animation_module.Animation(default_framerate=frame_rate)
        marker = self.visualizer["overlay/cm_marker"]
        marker.set_object(g.Sphere(0.008), g.MeshLambertMaterial(color=_hex((0.85, 0.1, 0.1, 1.0))))
        particles = playback.particles
        if particles is not None:
            radii = playback.particle_radii if playback.particle_radii is not None else np.full(particles.shape[1], PARTICLE_RADIUS)
            for j in range(particles.shape[1]):
                self.visualizer[f"overlay/particle_{j}"].set_object(
                    g.Sphere(float(radii[j])), g.MeshLambertMaterial(color=_hex(PARTICLE_COLOUR))
                )
        live = self._pinocchio.viewer

        def place(frame, index):
            self._pinocchio.viewer = frame
            self.display(playback.configurations[index])
            frame["overlay/cm_marker"].set_transform(tf.translation_matrix(self.in_front(playback.cm_path[index : index + 1])[0]))
            if particles is not None and particles.shape[2] == 2:  # on the deck's surface, in the machine's plane
                for j, (x, z) in enumerate(particles[index]):
                    frame[f"overlay/particle_{j}"].set_transform(tf.translation_matrix([x, 0.0, z + PARTICLE_RADIUS]))
            elif particles is not None:  # centres in the world; absent ones hidden
                for j, point in enumerate(particles[index]):
                    shown = bool(np.all(np.isfinite(point)))
                    frame[f"overlay/particle_{j}"].set_property("visible", "boolean", shown)
                    if shown:
                        frame[f"overlay/particle_{j}"].set_transform(tf.translation_matrix(point))

        try:
            for index in range(len(playback.configurations)):
                with animation.at_frame(self.visualizer, index) as frame:
                    place(frame, index)
            with animation.at_frame(self.visualizer, len(playback.configurations)) as frame:  # close the loop
                place(frame, 0)
        finally:
            self._pinocchio.viewer = live
        self.visualizer.set_animation(animation, play=True, repetitions=repetitions)

    def static_html(self) -> str:
        """The current scene and animation as one self-contained HTML page."""
        return self.visualizer.static_html()

    def save(self, path: Union[str, Path]) -> Path:
        """Write :meth:`static_html` to ``path`` atomically."""
        text = self.static_html()
        with atomic_path(path) as temporary:
            Path(temporary).write_text(text, encoding="utf-8")
        return Path(path)

    def embed(self, height: int = 420):
        """The scene inline in a notebook (the static page in an iframe; no server needed later)."""
        from IPython.display import HTML

        source = html.escape(self.static_html(), quote=True)
        return HTML(f'<div><iframe srcdoc="{source}" style="width: 100%; height: {height}px; border: none"></iframe></div>')

    def close(self) -> None:
        """Disconnect and stop the server process."""
        visualizer = getattr(self, "visualizer", None)
        if visualizer is not None:
            with contextlib.suppress(Exception):
                visualizer.window.zmq_socket.close(linger=0)
        self.server.stop()

    def _set_scene(self) -> None:
        """Light background, no grid, the camera in front of the machine."""
        tf = self._meshcat.transformations
        for node in ("/Grid", "/Axes"):
            self.visualizer[node].set_property("visible", False)
        self.visualizer["/Background"].set_property("top_color", [1.0, 1.0, 1.0])
        self.visualizer["/Background"].set_property("bottom_color", [0.82, 0.84, 0.86])
        target = self.machine_model.layout.platform_origin_in_world * np.array([1.0, 1.0, 0.8])
        self.visualizer["/Cameras/default"].set_transform(tf.translation_matrix(target))
        # the camera's position is in three.js axes under the "rotated" node: (x, z, −y) of the world
        offset = CAMERA_OFFSET
        self.visualizer["/Cameras/default/rotated/<object>"].set_property("position", [offset[0], offset[2], -offset[1]])


def _leg_visual_names(leg_name: str) -> tuple[str, str, str]:
    """(barrel, rod, piston head) as Pinocchio names a leg's URDF visuals: link name and index."""
    cylinder, piston = leg_link_names(leg_name)
    return f"{cylinder}_0", f"{piston}_0", f"{piston}_1"


def _caption_png(text: str, aspect: float) -> bytes:
    """The caption rendered as a PNG image of the given aspect ratio."""
    from pneuvib.plotting.figure_file import new_figure

    height_inches = 0.4
    figure = new_figure(figsize=(height_inches * aspect, height_inches), layout=None)
    figure.patch.set_facecolor("white")
    figure.text(0.5, 0.5, textwrap.fill(text, 64), ha="center", va="center", fontsize=9, linespacing=1.4)
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=200)
    return buffer.getvalue()
