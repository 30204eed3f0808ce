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
from pneuvib.exceptions import InvalidParameterError
from pneuvib.kinematics.inverse_kinematics import InverseKinematics, KinematicsResult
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
    """The prescribed platform motion the options describe."""
    ellipse = parse_ellipse_option(args.ellipse, "--ellipse", machine)
    return PlatformMotion.ellipse(
        **ellipse,
        frequency=args.frequency if args.frequency is not None else machine.drive.frequency,
        centre=(0.0, machine.geometry.pivot_height),
        tilt=math.radians(args.tilt),
        tilt_amplitude=math.radians(args.tilt_amplitude),
        tilt_phase=math.pi / 2.0,
        samples=args.samples,
    )


def run(args: argparse.Namespace) -> int:
    """Run the command; returns the exit code."""
    from pneuvib.model.mobility import is_spatial

    machine = machine_from_options(args, spatial=True)
    if is_spatial(machine):
        return _run_spatial(args, machine)
    for option in ("normal", "rotation", "rotation_amplitude", "rotation_phase"):
        if getattr(args, option) is not None:
            raise InvalidParameterError(
                "--" + option.replace("_", "-"),
                getattr(args, option),
                "no value for a planar machine: it sets a spatial machine's path (a planar one takes --tilt and --tilt-amplitude)",
            )
    result = InverseKinematics(machine).solve(motion_from_options(args, machine))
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
    else:
        print(summary(legs, machine_label(args), result))
        for path, what in ((args.csv, "samples"), (args.plot, "plot")):
            if path:
                print(f"{what} written to {path}")
    return 0


PLANAR_FIELDS = (("stroke", "m"), ("angle", "rad"), ("velocity", "m_s"), ("acceleration", "m_s2"))
SPATIAL_FIELDS = (("stroke", "m"), ("velocity", "m_s"), ("acceleration", "m_s2"), ("angle_x", "rad"), ("angle_y", "rad"))


def write_csv(time: np.ndarray, legs, path: str, fields: tuple = PLANAR_FIELDS) -> None:
    """One row per sample: time [s], then each leg's ``fields`` (name, unit): by default stroke [m],
    angle [rad], velocity [m/s], acceleration [m/s²] (a spatial machine's: ``SPATIAL_FIELDS``)."""
    header = ["time_s"] + [f"{leg.name}_{field}_{unit}" for leg in legs for field, unit in fields]
    columns = [time] + [getattr(leg, field) for leg in legs for field, _ in fields]
    with atomic_path(path) as temporary, open(temporary, "w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(header)
        writer.writerows(np.column_stack(columns).tolist())


def summary(legs, label: str, result: KinematicsResult) -> str:
    """A readable table of each leg's extremes."""
    lines = [
        f"pneuvib kinematics: {label}",
        "coordinates: world frame, z up; the platform moves in the x-z plane; angles from +x",
        f"{len(result.motion)} samples over one period; largest Jacobian condition number {np.max(result.condition):.3g}",
        f"{'leg':6} {'stroke [mm]':>22} {'angle [deg]':>20} {'velocity [m/s]':>20} {'accel. [m/s²]':>20}",
    ]
    for leg in legs:
        ranges = leg.extremes()
        lines.append(
            f"{leg.name:6} "
            f"{ranges['stroke']['min'] * 1e3:10.4f} {ranges['stroke']['max'] * 1e3:10.4f}  "
            f"{math.degrees(ranges['angle']['min']):9.4f} {math.degrees(ranges['angle']['max']):9.4f}  "
            f"{ranges['velocity']['min']:9.4f} {ranges['velocity']['max']:9.4f}  "
            f"{ranges['acceleration']['min']:9.3f} {ranges['acceleration']['max']:9.3f}"
        )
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
        raise InvalidParameterError(option, text, "three numbers X,Y,Z" + (" [deg]" if degrees else ""))
    return np.radians(values) if degrees else np.array(values)


def _run_spatial(args: argparse.Namespace, machine) -> int:
    """A spatial machine's legs over a CM ellipse in any plane with an oscillating attitude."""
    from pneuvib.kinematics.spatial_inverse_kinematics import SpatialInverseKinematics
    from pneuvib.kinematics.platform_motion import PlatformMotion

    for option, value in (("--tilt", args.tilt), ("--tilt-amplitude", args.tilt_amplitude)):
        if value:
            raise InvalidParameterError(
                option, value, "0 for a spatial machine: its attitude is set by --rotation, --rotation-amplitude and --rotation-phase"
            )
    ellipse = parse_ellipse_option(args.ellipse, "--ellipse", machine)
    motion = PlatformMotion.spatial_ellipse(
        ellipse["a"],
        ellipse["b"],
        alpha=ellipse["alpha"],
        frequency=args.frequency if args.frequency is not None else machine.drive.frequency,
        centre=(0.0, 0.0, machine.geometry.pivot_height),
        normal=_vector_option(args.normal, "--normal", (0.0, 1.0, 0.0), degrees=False),
        rotation=_vector_option(args.rotation, "--rotation"),
        rotation_amplitude=_vector_option(args.rotation_amplitude, "--rotation-amplitude"),
        rotation_phase=_vector_option(args.rotation_phase, "--rotation-phase"),
        samples=args.samples,
    )
    result = SpatialInverseKinematics(machine).solve(motion)
    selected = [leg.name for leg in result.legs] if not args.legs else [name.strip() for name in args.legs.split(",")]
    legs = [result.leg(name) for name in selected]
    if args.plot:
        from pneuvib.plotting.kinematics_plot import plot_kinematics

        plot_kinematics(KinematicsResult(result.motion, tuple(legs), result.condition), args.plot)
    if args.csv:
        write_csv(motion.time, legs, args.csv, SPATIAL_FIELDS)
    if args.json:
        data = result.as_dict()
        data["legs"] = {leg.name: data["legs"][leg.name] for leg in legs}
        print(json.dumps(data))
        return 0
    lines = [
        f"pneuvib kinematics (spatial): {machine_label(args)}",
        "coordinates: world frame, z up; the CM's ellipse in its plane, the attitude's rotation vector; angles of each "
        "leg's universal joint about its leg frame's x, then y",
        f"{len(motion)} samples over one period; largest Jacobian condition number {np.max(result.condition):.3g}",
        f"{'leg':6} {'stroke [mm]':>22} {'velocity [m/s]':>20} {'accel. [m/s²]':>20} {'angle x [deg]':>20} {'angle y [deg]':>20}",
    ]
    for leg in legs:
        r = leg.extremes()
        lines.append(
            f"{leg.name:6} {r['stroke']['min'] * 1e3:10.4f} {r['stroke']['max'] * 1e3:10.4f}  {r['velocity']['min']:9.4f} "
            f"{r['velocity']['max']:9.4f}  {r['acceleration']['min']:9.3f} {r['acceleration']['max']:9.3f}  "
            f"{math.degrees(r['angle_x']['min']):9.4f} {math.degrees(r['angle_x']['max']):9.4f}  "
            f"{math.degrees(r['angle_y']['min']):9.4f} {math.degrees(r['angle_y']['max']):9.4f}"
        )
    for path, what in ((args.csv, "samples"), (args.plot, "plot")):
        if path:
            lines.append(f"{what} written to {path}")
    print("\n".join(lines))
    return 0
