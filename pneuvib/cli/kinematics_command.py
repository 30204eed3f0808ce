"""``pneuvib kinematics``: the legs' strokes and angles for a prescribed CM ellipse."""

from __future__ import annotations

import argparse
import csv
import json
import math

import numpy as np

from pneuvib.atomic_file import atomic_path
from pneuvib.cli.ellipse_option import parse_ellipse_option
from pneuvib.cli.machine_options import (
    add_machine_options,
    machine_from_options,
    machine_label,
)
from pneuvib.cli.output_paths import FIGURE_FILE, output_path
from pneuvib.exceptions import InputError
from pneuvib.kinematics.inverse_kinematics import KinematicsResult
from pneuvib.kinematics.platform_motion import PlatformMotion
from pneuvib.machine.parameters import Machine


def add_parser(subparsers) -> None:
    """Register the command."""
    parser = subparsers.add_parser(
        "kinematics",
        help="inverse kinematics of the legs for a prescribed CM ellipse",
        description="Closed-form inverse kinematics over one period of a CM ellipse "
        "r = centre + R(alpha) (a cos wt, b sin wt) about the reference pose; by default the "
        "paper's section-5 path (x_a, z_a of [kinematics]). Coordinates: world frame, z up; "
        "the platform moves in the x-z plane. Angles are leg inclinations from +x.",
    )
    add_machine_options(parser)
    parser.add_argument(
        "--ellipse",
        metavar="a=…,b=…,alpha=…",
        help="semi-axes a, b [m] and inclination alpha [deg] of the CM ellipse "
        "(default: a = kinematics.semi_axis_x, b = kinematics.semi_axis_z, alpha = 0)",
    )
    parser.add_argument("--tilt", type=float, default=0.0, metavar="DEG", help="platform tilt held during the motion [deg]")
    parser.add_argument(
        "--tilt-amplitude", type=float, default=0.0, metavar="DEG", help="tilt oscillation amplitude, in phase with x [deg]"
    )
    parser.add_argument(
        "--normal",
        metavar="X,Y,Z",
        help="spatial machines: the normal of the ellipse's plane (default 0,1,0: "
        "the x-z plane); alpha turns the major axis from the world x axis projected on the plane",
    )
    parser.add_argument("--rotation", metavar="DEG,DEG,DEG", help="spatial machines: the attitude's mean rotation vector, world axes [deg]")
    parser.add_argument(
        "--rotation-amplitude", metavar="DEG,DEG,DEG", help="spatial machines: its oscillation's amplitude per world axis [deg]"
    )
    parser.add_argument(
        "--rotation-phase",
        metavar="DEG,DEG,DEG",
        help="spatial machines: its phase per axis, r(t) = mean + amplitude cos(wt + phase) [deg] (default 0,0,0)",
    )
    parser.add_argument("--frequency", type=float, metavar="HZ", help="frequency of the path (default drive.frequency)")
    parser.add_argument("--samples", type=int, default=256, help="samples over the period (default 256)")
    parser.add_argument("--legs", metavar="NAME,…", help="report only these legs")
    output = parser.add_mutually_exclusive_group()
    output.add_argument("--json", action="store_true", help="print one JSON object of per-leg extremes")
    output.add_argument("--csv", metavar="FILE", type=output_path(), help="write the sampled motion of every leg as CSV")
    parser.add_argument("--plot", metavar="FILE.png", type=FIGURE_FILE, help="plot strokes, angles, velocities and accelerations")
    parser.set_defaults(run=run)


def motion_from_options(args: argparse.Namespace, machine: Machine) -> PlatformMotion:
    """The prescribed platform motion the options describe, in the machine's chart's coordinates: a
    planar machine's CM ellipse in the x–z plane with its tilt (``--tilt``, ``--tilt-amplitude``), a
    spatial machine's in any plane with an oscillating attitude (``--normal``, ``--rotation``…)."""
    from pneuvib.model.mobility import is_spatial

    frequency = args.frequency if args.frequency is not None else machine.drive.frequency
    planar, spatial = ("--tilt", "--tilt-amplitude"), ("--normal", "--rotation", "--rotation-amplitude", "--rotation-phase")
    for option in planar if is_spatial(machine) else spatial:
        value = getattr(args, option[2:].replace("-", "_"))
        if value:
            raise InputError(
                option,
                value,
                "0 for a spatial machine: its attitude is set by --rotation, --rotation-amplitude and --rotation-phase"
                if is_spatial(machine)
                else "no value for a planar machine: it sets a spatial machine's path (a planar one takes --tilt and --tilt-amplitude)",
            )
    ellipse = parse_ellipse_option(args.ellipse, "--ellipse", machine)
    if not is_spatial(machine):
        return PlatformMotion.ellipse(
            **ellipse,
            frequency=frequency,
            centre=(0.0, machine.geometry.pivot_height),
            tilt=math.radians(args.tilt),
            tilt_amplitude=math.radians(args.tilt_amplitude),
            tilt_phase=math.pi / 2.0,
            samples=args.samples,
        )
    return PlatformMotion.spatial_ellipse(
        ellipse["a"],
        ellipse["b"],
        alpha=ellipse["alpha"],
        frequency=frequency,
        centre=(0.0, 0.0, machine.geometry.pivot_height),
        normal=_vector_option(args.normal, "--normal", (0.0, 1.0, 0.0), degrees=False),
        rotation=_vector_option(args.rotation, "--rotation"),
        rotation_amplitude=_vector_option(args.rotation_amplitude, "--rotation-amplitude"),
        rotation_phase=_vector_option(args.rotation_phase, "--rotation-phase"),
        samples=args.samples,
    )


def run(args: argparse.Namespace) -> int:
    """Run the command; returns the exit code."""
    from pneuvib.kinematics import inverse_kinematics_of

    machine = machine_from_options(args)
    result = inverse_kinematics_of(machine).solve(motion_from_options(args, machine))
    names = [leg.name for leg in result.legs]
    selected = names if not args.legs else [name.strip() for name in args.legs.split(",")]
    legs = [result.leg(name) for name in selected]
    if args.plot:
        from pneuvib.plotting.kinematics_plot import plot_kinematics

        plot_kinematics(KinematicsResult(result.motion, tuple(legs), result.condition), args.plot)
    if args.csv:
        write_csv(result.motion.time, legs, args.csv)
    if args.json:
        data = result.as_dict()
        data["legs"] = {leg.name: data["legs"][leg.name] for leg in legs}
        print(json.dumps(data))
        return 0
    print(summary(legs, machine_label(args), result))
    for path, what in ((args.csv, "samples"), (args.plot, "plot")):
        if path:
            print(f"{what} written to {path}")
    return 0


UNITS = {"stroke": "m", "velocity": "m_s", "acceleration": "m_s2"}  # the CSV's; every other field is an angle [rad]
SHOWN = {"stroke": ("mm", 1e3, "10.4f"), "velocity": ("m/s", 1.0, "9.4f"), "acceleration": ("m/s²", 1.0, "9.3f")}  # the summary's


def write_csv(time: np.ndarray, legs, path: str) -> None:
    """One row per sample: time [s], then each leg's fields, as its ``extremes`` name them: a planar
    leg's stroke [m], angle [rad], velocity [m/s] and acceleration [m/s²], a spatial leg's stroke,
    velocity, acceleration and its universal joint's angle_x and angle_y [rad]."""
    fields = list(legs[0].extremes())
    header = ["time_s"] + [f"{leg.name}_{field}_{UNITS.get(field, 'rad')}" for leg in legs for field in fields]
    columns = [time] + [getattr(leg, field) for leg in legs for field in fields]
    with atomic_path(path) as temporary, open(temporary, "w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(header)
        writer.writerows(np.column_stack(columns).tolist())


def summary(legs, label: str, result: KinematicsResult) -> str:
    """A readable table of each leg's extremes (angles: a planar leg's inclination from +x, a
    spatial leg's universal joint about its leg frame's x, then y)."""
    fields = list(legs[0].extremes())
    lines = [
        f"pneuvib kinematics: {label}",
        "coordinates: world frame, z up; angles: a planar leg's from +x, a universal joint's about its leg frame's x, then y",
        f"{len(result.motion)} samples over one period; largest Jacobian condition number {np.max(result.condition):.3g}",
        f"{'leg':6} " + " ".join(f"{field.replace('_', ' ') + ' [' + SHOWN.get(field, ('deg',))[0] + ']':>21}" for field in fields),
    ]
    for leg in legs:
        ranges, cells = leg.extremes(), []
        for field in fields:
            _, scale, form = SHOWN.get(field, ("deg", math.degrees(1.0), "9.4f"))
            cells.append(f"{ranges[field]['min'] * scale:{form}} {ranges[field]['max'] * scale:{form}}")
        lines.append(f"{leg.name:6} " + "  ".join(f"{cell:>20}" for cell in cells))
    return "\n".join(lines)


def _vector_option(text, option: str, default=(0.0, 0.0, 0.0), *, degrees: bool = True) -> np.ndarray:
    """'X,Y,Z' → a 3-vector (degrees to radians when ``degrees``)."""
    if text is None:
        return np.asarray(default, dtype=float)
    try:
        values = [float(item) for item in text.split(",")]
    except ValueError:
        values = []
    if len(values) != 3:
        raise InputError(option, text, "three numbers X,Y,Z" + (" [deg]" if degrees else ""))
    return np.radians(values) if degrees else np.array(values)
