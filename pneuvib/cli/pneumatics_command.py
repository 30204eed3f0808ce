"""``pneuvib pneumatics``: pressure ↔ stiffness, force–stroke curves and actuator force limits."""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from pneuvib.cli.machine_options import (
    add_machine_options,
    machine_from_options,
    machine_label,
)
from pneuvib.cli.output_paths import FIGURE_FILE, output_path
from pneuvib.exceptions import InputError
from pneuvib.pneumatics.report import pneumatics_report

BAR = 1e5


def add_parser(subparsers) -> None:
    """Register the command."""
    parser = subparsers.add_parser(
        "pneumatics",
        help="gas-spring stiffness from charge pressure, force-stroke curves, actuator force limits",
        description="Tabulate each leg's gas spring (charge pressure <-> small-signal stiffness, "
        "force-stroke curve) and the actuators' force limit from the supply pressure. Charge "
        "pressures are absolute, the supply pressure is gauge; SI units in --json.",
    )
    add_machine_options(parser)
    parser.add_argument("--strokes", metavar="LO:HI:N", help="strokes of the force-stroke curve [m] (default: the whole cylinder)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument(
        "--plot", metavar="FILE.png", type=FIGURE_FILE, help="plot stiffness vs pressure, force vs stroke and the supply limit"
    )
    parser.add_argument(
        "--pose",
        metavar="tilt=5deg[,z=…,x=…]",
        help="instead: the supports' charge pressures that hold the "
        "platform at rest at this tilt (deg or rad; positive lifts the +x end) and, if given, this CM height "
        "z or x [m, or mm with the suffix]: per leg the charges, the spring's force along the leg, the "
        "stiffness and the stroke, and the pose (world x-z plane, z up). A spatial machine's pose gives "
        "tilt_x and tilt_y, the attitude's rotation vector about world x and y (tilt_y = -tilt), and "
        "optionally x, y, z and tilt_z: tilt_x=0.2deg,tilt_y=-0.5deg",
    )
    parser.add_argument(
        "--rod-pressure",
        type=float,
        metavar="PA",
        help="with --pose: every support's rod-side charge [Pa absolute] (default: each one's present one); the cap sides are solved for",
    )
    parser.add_argument(
        "--at-rest",
        action="store_true",
        help="with --pose: hold the tilt at rest (the static pose); by "
        "default the tilt is the platform's mean tilt in operation, over the periodic steady state, which "
        "simulate reports as mean.tilt",
    )
    parser.add_argument(
        "--save-machine",
        metavar="FILE.toml",
        type=output_path(suffixes=(".toml",)),
        help="with --pose: write the machine with those charges, which every command's --machine accepts",
    )
    parser.set_defaults(run=run)


def parse_pose(text: str, keys: tuple = ("x", "z", "tilt"), levels: tuple = ("tilt",)) -> dict:
    """``tilt=5deg,z=0.25,x=-3mm`` → {"tilt" [rad], "z" [m], "x" [m]}: the machine's pose ``keys``
    (:func:`~pneuvib.statics.pose_charge.pose_keys`), the tilts in deg or rad and the positions in m
    or mm, the ``levels`` given."""
    tilts = [key for key in keys if key.startswith("tilt")]
    allowed = (
        ", ".join(f"{key}=ANGLE" for key in levels)
        + " with deg or rad (e.g. "
        + ",".join(f"{key}=0.5deg" for key in levels)
        + "), then optionally "
        + ", ".join(f"{key}=…" for key in keys if key not in levels)
        + " (positions in m or with mm), comma-separated"
    )
    lengths = {"mm": 1e-3, "m": 1.0, "": 1.0}
    units = {key: {"deg": np.pi / 180.0, "rad": 1.0} if key in tilts else lengths for key in keys}  # suffix → SI scale, longest first
    pose = {}
    for item in text.split(","):
        key, _, value = item.strip().partition("=")
        if key not in units or key in pose:
            raise InputError("--pose", text, allowed)
        for suffix, scale in units[key].items():
            if value.endswith(suffix):
                try:
                    pose[key] = float(value[: len(value) - len(suffix)]) * scale
                except ValueError:
                    continue
                break
        else:
            raise InputError(f"--pose {key}", value, allowed)
        if not np.isfinite(pose[key]):
            raise InputError(f"--pose {key}", value, "a finite number")
    if any(key not in pose for key in levels):
        raise InputError("--pose", text, allowed)
    return pose


def parse_strokes(text: str) -> np.ndarray:
    """``lo:hi:n`` → n strokes [m]."""
    parts = text.split(":")
    try:
        low, high, count = float(parts[0]), float(parts[1]), int(parts[2])
    except (ValueError, IndexError):
        raise InputError("--strokes", text, "LO:HI:N, e.g. -0.01:0.01:21") from None
    if len(parts) != 3 or not low < high or count < 2:
        raise InputError("--strokes", text, "LO:HI:N with LO < HI and N >= 2")
    return np.linspace(low, high, count)


def run(args: argparse.Namespace) -> int:
    """Run the command; returns the exit code."""
    for option in ("rod_pressure", "save_machine", "at_rest"):
        if getattr(args, option) not in (None, False) and args.pose is None:
            raise InputError("--" + option.replace("_", "-"), getattr(args, option), "only with --pose")
    machine = machine_from_options(args)
    if args.pose is not None:
        from pneuvib.statics import pose_keys

        return _run_pose(args, machine, parse_pose(args.pose, *pose_keys(machine)))
    report = pneumatics_report(machine, parse_strokes(args.strokes) if args.strokes else None)
    if args.plot:
        from pneuvib.plotting.pneumatics_plot import plot_pneumatics

        plot_pneumatics(machine, args.plot)
    if args.json:
        print(json.dumps(report))
        return 0
    atmosphere = report["atmospheric_pressure"]
    lines = [
        f"pneuvib pneumatics: {machine_label(args)}",
        f"polytropic index n = {machine.pneumatics.polytropic_index:g}; pressures in bar, charge absolute (gauge in brackets)",
        f"{'leg':6} {'charge p1':>16} {'rod side p2':>12} {'k [N/mm]':>9} {'k range [N/mm]':>16} {'V1 [cm³]':>9} {'A1 [cm²]':>9} {'F(0) [N]':>9}",
    ]
    for name, leg in report["legs"].items():
        k_range = leg["stiffness_range"]
        lines.append(
            f"{name:6} {leg['charge_pressure'] / BAR:7.3f} ({(leg['charge_pressure'] - atmosphere) / BAR:5.2f}) "
            f"{leg['rod_side_pressure'] / BAR:12.3f} {leg['stiffness'] / 1e3:9.2f} "
            f"{k_range['min'] / 1e3:7.1f}..{k_range['max'] / 1e3:<7.1f} "
            f"{leg['chamber_volume'] * 1e6:9.2f} {leg['piston_area'] * 1e4:9.3f} {leg['preload']:9.1f}"
        )
    actuator = report["actuator"]
    lines += [
        f"actuators: supply {actuator['supply_pressure'] / BAR:.2f} bar gauge gives F_max = {actuator['max_force']:.0f} N, "
        f"so F0 (sin + 1) is deliverable up to F0 = {actuator['max_force_amplitude']:.0f} N",
        f"the drive's F0 = {actuator['force_amplitude']:.0f} N needs {actuator['supply_pressure_needed'] / BAR:.2f} bar gauge",
    ]
    if args.plot:
        lines.append(f"plot written to {args.plot}")
    print("\n".join(lines))
    return 0


def _run_pose(args: argparse.Namespace, machine, pose: dict) -> int:
    """``--pose``: the charges for the pose, printed, and the machine saved if asked."""
    from pneuvib.machine.machine_file import save_machine
    from pneuvib.statics import charge_for_operating_tilt, charge_for_pose

    solve = charge_for_pose if args.at_rest else charge_for_operating_tilt
    result = solve(machine, pose, args.rod_pressure)
    if args.json:
        print(json.dumps(result.as_dict()))
    else:
        planar = "tilt" in result.pose
        lines = [
            f"pneuvib pneumatics --pose {args.pose}: {machine_label(args)}",
            "coordinates: world frame, z up; "
            + (
                "the platform moves in the x-z plane; tilt positive lifts the +x end"
                if planar
                else "tilt_x, tilt_y, tilt_z: the attitude's rotation vector (right-handed about world x, y, z)"
            ),
            f"pose held at rest (mean drive F0): {_pose_text(result.pose)}",
            *([] if result.mean_pose is None else [f"mean pose in operation (periodic steady state): {_pose_text(result.mean_pose)}"]),
            "pressures absolute, charged at the reference pose; force: the spring's along the leg at the pose, lengthening positive",
            f"{'leg':6} {'cap [bar]':>10} {'rod [bar]':>10} {'force [N]':>10} {'k [N/mm]':>9} {'stroke [mm]':>12}",
        ]
        for name, leg in result.legs.items():
            lines.append(
                f"{name:6} {leg['cap_pressure'] / BAR:10.4f} {leg['rod_pressure'] / BAR:10.4f} {leg['force']:10.2f} "
                f"{leg['stiffness'] / 1e3:9.2f} {leg['stroke'] * 1e3:12.4f}" + ("  (solved)" if name in result.adjusted else "")
            )
        print("\n".join(lines))
    if args.save_machine:
        from pneuvib import __version__

        header = [
            f"Written by pneuvib {__version__} pneumatics --pose {args.pose}"
            + (f" --rod-pressure {args.rod_pressure:g}" if args.rod_pressure is not None else "")
            + (" --at-rest" if args.at_rest else ""),
            f"from {machine_label(args)}: the supports charged to hold the platform at rest at",
            f"{_pose_text(result.pose)} (world frame, z up)"
            + ("." if result.mean_pose is None else f"; mean pose in operation {_pose_text(result.mean_pose)}."),
            "legs.<name>.charge_pressure and rod_pressure are absolute, at the reference pose.",
        ]
        save_machine(args.save_machine, args.machine, [*args.overrides, *(f"{k}={v!r}" for k, v in result.overrides.items())], header)
        print(f"machine written to {args.save_machine}", file=sys.stderr if args.json else sys.stdout)
    return 0


def _pose_text(pose: dict) -> str:
    """``x = … mm, z = … mm, tilt = … deg``: positions in mm, tilts in degrees."""
    return ", ".join(
        f"{key} = {np.degrees(value):.4f} deg" if key.startswith("tilt") else f"{key} = {value * 1e3:.4f} mm" for key, value in pose.items()
    )
