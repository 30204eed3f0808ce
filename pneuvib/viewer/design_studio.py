"""An interactive design study for Jupyter: sliders for the drive, the supports and the deck; the CM
ellipse, the deck profile, the feasibility items and the machine in meshcat follow each move.

:class:`DesignStudy` is the computation (no widgets): a machine's values in, one
:class:`StudyResult` out, on the linear model or the collocation, the models of a geometry
built once. :class:`DesignStudio` puts ipywidgets (an optional backend, imported lazily)
around it. World frame z up, SI units; the sliders show F0 [N], Δφ [rad], k [N/mm], f [Hz]
and the deck's inclination [deg].
"""

from __future__ import annotations

import math
import time as clock
from dataclasses import dataclass
from typing import Optional

import numpy as np

from pneuvib.exceptions import InputError, PneuvibError
from pneuvib.machine import load_machine
from pneuvib.model.mobility import machine_model_of, moves_in_plane

METHODS = ("linear", "periodic")
# control → (machine key, the slider's label, the slider's unit in SI)
CONTROLS = {
    "force_amplitude": ("drive.force_amplitude", "F0 [N]", 1.0),
    "phase_offset": ("drive.phase_offset", "Δφ [rad]", 1.0),
    "stiffness": ("supports.stiffness", "k [N/mm]", 1e3),
    "frequency": ("drive.frequency", "f [Hz]", 1.0),
    "deck_inclination": ("deck.inclination", "deck [deg]", math.pi / 180.0),
}


@dataclass(frozen=True)
class StudyResult:
    """What one setting of the controls gives.

    Attributes:
        overrides: The machine values set, by key (SI).
        ellipse: The CM ellipse: ``a``, ``b`` [m] and, on a planar machine, ``alpha_deg``
            [deg] (from +x in the x-z plane), ``xa``, ``za`` [m].
        positions: Deck coordinate s of each deck point from the deck's centre [m], shape (n,).
        throw_numbers: Each point's throw number Γ [-], shape (n,).
        velocities: Each point's conveying velocity along the deck [m/s], shape (n,).
        multistable: Which points reach more than one motion from the placement phases (planar
            machines; None on a spatial one, whose particle model starts from one placement).
        feasibility: Each feasibility item's name → True when within its limit.
        error: Why there is no result (an unstable machine, a failed solve), else "".
        wall_s: Wall time of the evaluation [s].
    """

    overrides: dict
    ellipse: dict
    positions: np.ndarray
    throw_numbers: np.ndarray
    velocities: np.ndarray
    multistable: Optional[np.ndarray]
    feasibility: dict
    error: str
    wall_s: float


class DesignStudy:
    """A machine's steady state, deck profile and feasibility for values set by key.

    Args:
        machine: A machine file or a shipped machine's name ("reference", "hexapod").
        method: "linear" (the linear model) or "periodic" (collocation).
        points: Deck points from end to end, along the deck's centre line on a spatial machine
            (default 21 on a planar machine; 5 on a spatial one, whose particle model takes about a
            second a point).
    """

    def __init__(self, machine: str = "reference", *, method: str = "linear", points: Optional[int] = None):
        if method not in METHODS:
            raise InputError("method", method, "one of " + ", ".join(METHODS))
        self.machine = load_machine(machine)
        self.spatial = not moves_in_plane(self.machine)  # its deck read by the surface model, along its centre line
        points = (5 if self.spatial else 21) if points is None else points
        if not (isinstance(points, int) and points >= 2):
            raise InputError("points", points, "an integer >= 2")
        self.method, self.points = method, points
        from pneuvib.steady_state.methods import SteadyStateEvaluator

        self._evaluator = SteadyStateEvaluator(method)  # its models kept across moves

    def nominal(self) -> dict:
        """The controls' values at the machine's own (in the sliders' units)."""
        data = self.machine.to_dict()
        values = {}
        for name, (key, _, scale) in CONTROLS.items():
            section, field = key.split(".")
            values[name] = float(data[section][field]) / scale
        return values

    def evaluate(self, values: dict) -> StudyResult:
        """The result at ``values`` (controls by name, in the sliders' units; missing ones nominal)."""
        start = clock.perf_counter()
        unknown = sorted(set(values) - set(CONTROLS))
        if unknown:
            raise InputError(unknown[0], values[unknown[0]], "one of " + ", ".join(CONTROLS))
        overrides = {CONTROLS[name][0]: float(value) * CONTROLS[name][2] for name, value in {**self.nominal(), **values}.items()}
        machine = self.machine.with_overrides(overrides)
        try:
            ellipse, profile, feasibility = (self._spatial if self.spatial else self._planar)(machine)
        except PneuvibError as error:
            empty = np.zeros(0)
            return StudyResult(overrides, {}, empty, empty, empty, None, {}, str(error), clock.perf_counter() - start)
        positions, throws, velocities, multistable = profile
        return StudyResult(overrides, ellipse, positions, throws, velocities, multistable, feasibility, "", clock.perf_counter() - start)

    def _steady_state(self, machine):
        (result,) = self._evaluator.steady_states([machine])
        if isinstance(result, PneuvibError):
            raise result
        return result

    def _planar(self, machine):
        from pneuvib.deck.deck_profile import deck_profile
        from pneuvib.feasibility.feasibility_report import feasibility_report

        result = self._steady_state(machine)
        profile = deck_profile(machine, result.period, self.points)
        report = feasibility_report(machine, result.period, modes=self._evaluator.modes(machine))
        e = result.ellipse
        ellipse = {"a": e.a, "b": e.b, "alpha_deg": e.alpha_deg, "xa": e.xa, "za": e.za, "period": result.period}
        deck = (
            profile.positions,
            np.array([p.throw_number for p in profile.points]),
            np.array([c.conveying_velocity for c in profile.conveying]),
            profile.multistable,
        )
        return ellipse, deck, {check.name: check.ok for check in report.checks}

    def _spatial(self, machine):
        from pneuvib.deck.surface_motion import surface_positions, surface_profile
        from pneuvib.feasibility.feasibility_report import feasibility_report

        steady = self._steady_state(machine)
        points = surface_profile(machine, steady.period_poses(), surface_positions(machine, self.points, 1))
        report = feasibility_report(machine, steady.period, modes=self._evaluator.modes(machine))
        ellipse = {"a": steady.a, "b": steady.b, "steady_state": steady}
        deck = (
            np.array([p.position[0] for p in points]),
            np.array([p.throw_number for p in points]),
            np.array([p.conveying.conveying_velocity[0] for p in points]),
            None,
        )
        return ellipse, deck, {check.name: check.ok for check in report.checks}


class DesignStudio:
    """The widgets around a :class:`DesignStudy`: display :attr:`widget` in a notebook.

    Args:
        machine: A machine file or a shipped machine's name ("reference", "hexapod").
        method: "linear" or "periodic".
        viewer: Show the machine in meshcat (a server on 127.0.0.1) under the plots.

    Raises:
        InputError: ipywidgets is not installed.
    """

    def __init__(self, machine: str = "reference", *, method: str = "linear", viewer: bool = True):
        try:
            import ipywidgets as widgets
        except ImportError:
            raise InputError.not_installed("ipywidgets", "pip install 'pneuvib[notebooks]'") from None
        self._widgets = widgets
        self.method, self.show_viewer = method, viewer
        self.viewer = None
        shipped = ["reference", "hexapod"]
        self.machine_choice = widgets.Dropdown(
            options=shipped + ([] if machine in shipped else [str(machine)]), value=str(machine), description="machine"
        )
        self.machine_choice.observe(lambda change: self._load(change["new"]), names="value")
        self.figure_output, self.status, self.marks = widgets.Output(), widgets.HTML(), widgets.HBox()
        self.view_output = widgets.Output()
        self.controls: dict = {}
        self.sliders = widgets.VBox()
        self.widget = widgets.VBox([self.machine_choice, self.sliders, self.status, self.marks, self.figure_output, self.view_output])
        self.result: Optional[StudyResult] = None
        self.refreshes = 0
        self._load(machine)

    def _load(self, machine: str) -> None:
        widgets = self._widgets
        self.study = DesignStudy(machine, method=self.method)
        nominal = self.study.nominal()
        self.controls = {}
        for name, (_, label, _) in CONTROLS.items():
            value = nominal[name]
            if name == "deck_inclination":
                low, high, step = -15.0, 15.0, 0.5
            elif name == "phase_offset":
                low, high, step = 0.0, 2.0 * math.pi, 0.01
            else:
                low, high, step = 0.5 * value, 1.5 * value, value / 200.0
            slider = widgets.FloatSlider(
                value=value,
                min=low,
                max=high,
                step=step,
                description=label,
                continuous_update=False,
                readout_format=".4g",
                style={"description_width": "90px"},
                layout={"width": "480px"},
            )
            slider.observe(lambda change: self.refresh(), names="value")
            self.controls[name] = slider
        self.sliders.children = list(self.controls.values())
        self.close()  # another machine: another model in meshcat
        self.view_output.clear_output()
        self.refresh()

    def values(self) -> dict:
        """The controls' values, in the sliders' units."""
        return {name: slider.value for name, slider in self.controls.items()}

    def refresh(self) -> StudyResult:
        """Evaluate the controls' values and redraw every output."""
        self.result = self.study.evaluate(self.values())
        self.refreshes += 1
        self._draw()
        return self.result

    def _draw(self) -> None:
        from IPython.display import display

        result, widgets = self.result, self._widgets
        if result.error:
            self.status.value = f"<b>no steady state</b>: {result.error}"
            self.marks.children = []
            return
        e = result.ellipse
        alpha = f", α1 = {e['alpha_deg']:.1f}°" if "alpha_deg" in e else ""
        self.status.value = (
            f"CM ellipse a = {e['a'] * 1e3:.3f} mm, b = {e['b'] * 1e3:.3f} mm{alpha}; mean conveying "
            f"{np.mean(result.velocities) * 1e3:.1f} mm/s; {result.wall_s * 1e3:.0f} ms ({self.method})"
        )
        self.marks.children = [
            widgets.HTML(
                f"<span style='padding: 2px 8px; margin-right: 4px; border-radius: 4px; "
                f"background: {'#c8e6c9' if ok else '#ffcdd2'}'>{'✓' if ok else '✗'} {name}</span>"
            )
            for name, ok in result.feasibility.items()
        ]
        self.figure_output.clear_output(wait=True)
        with self.figure_output:
            display(study_figure(result))
        if self.show_viewer:
            self._show_machine()

    def _show_machine(self) -> None:
        from IPython.display import IFrame, display

        from pneuvib.viewer.meshcat_viewer import MeshcatViewer
        from pneuvib.viewer.playback import Playback

        machine = self.study.machine.with_overrides(self.result.overrides)
        model = machine_model_of(machine)
        if self.study.spatial:
            playback = Playback.from_steady_state(model, self.result.ellipse["steady_state"])
        else:
            period = self.result.ellipse["period"]
            playback = Playback.from_poses(
                model, period.times, period.poses, centre=period.mean_pose, label="design studio", ellipse=_ellipse_outline(period)
            )
        if self.viewer is None:
            self.viewer = MeshcatViewer(model)
            with self.view_output:
                display(IFrame(self.viewer.url, width="100%", height=420))
        self.viewer.show(playback)

    def close(self) -> None:
        """Stop the meshcat server."""
        if self.viewer is not None:
            self.viewer.close()
            self.viewer = None


def _ellipse_outline(period) -> np.ndarray:
    """The first-harmonic CM outline (x, z) about the period's mean [m], shape (97, 2)."""
    times, poses, omega = period.times, period.poses, period.angular_frequency
    coefficients = 2.0 * np.mean((poses[:, :2] - poses[:, :2].mean(axis=0)) * np.exp(-1j * omega * times)[:, None], axis=0)
    theta = np.linspace(0.0, 2.0 * np.pi, 97)
    return np.real(np.exp(1j * theta)[:, None] * coefficients[None, :])


def study_figure(result: StudyResult):
    """The CM ellipse (planar: in the x-z plane) and the deck profile (Γ and the conveying velocity along the deck)."""
    from pneuvib.plotting.figure_file import new_figure

    figure = new_figure(figsize=(10, 3.6))
    path, deck = figure.subplots(1, 2, width_ratios=[1, 1.6])
    e = result.ellipse
    if "period" in e:
        outline = _ellipse_outline(e["period"]) * 1e3
        path.plot(outline[:, 0], outline[:, 1])
        path.set_xlabel("x − x̄ [mm]")
        path.set_ylabel("z − z̄ [mm] (up)")
    else:
        steady = e["steady_state"]
        theta = np.linspace(0.0, 2.0 * np.pi, 97)
        outline = steady.cm_amplitude * np.cos(theta[:, None] + steady.cm_phase) * 1e3
        path.plot(outline[:, 0], outline[:, 2], label="x-z")
        path.plot(outline[:, 1], outline[:, 2], label="y-z")
        path.set_xlabel("x − x̄, y − ȳ [mm]")
        path.set_ylabel("z − z̄ [mm] (up)")
        path.legend(fontsize="small")
    path.set_aspect("equal", adjustable="datalim")
    path.set_title(f"CM: a = {e['a'] * 1e3:.3f} mm, b = {e['b'] * 1e3:.3f} mm", fontsize="medium")
    s = result.positions * 1e3
    deck.plot(s, result.velocities * 1e3, "o-", ms=3, color="C0")
    deck.axhline(0.0, color="0.6", lw=0.6)
    deck.set_xlabel("deck coordinate s [mm] (toward +x)")
    deck.set_ylabel("conveying velocity [mm/s]", color="C0")
    throw = deck.twinx()
    throw.plot(s, result.throw_numbers, "s--", ms=3, color="C1")
    throw.set_ylabel("throw number Γ", color="C1")
    if result.multistable is not None and np.any(result.multistable):
        deck.plot(s[result.multistable], result.velocities[result.multistable] * 1e3, "kx", label="multistable")
    return figure
