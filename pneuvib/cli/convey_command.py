"""``pneuvib convey``: the deck's motion point by point, and the material it conveys and screens."""

from __future__ import annotations

import argparse
import json
import math
import time as clock
from typing import Optional

import numpy as np

from pneuvib.cli.machine_options import (
    add_machine_options,
    machine_from_options,
    machine_label,
)
from pneuvib.cli.output_paths import FIGURE_FILE
from pneuvib.deck.placement_ensemble import DEFAULT_PLACEMENTS
from pneuvib.exceptions import InputError
from pneuvib.steady_state.methods import METHODS


def add_parser(subparsers) -> None:
    """Register the command."""
    parser = subparsers.add_parser(
        "convey",
        help="the deck's motion point by point, and the conveying and screening of the material on it",
        description="Each deck point's steady motion in the deck frame (t along the deck, positive toward its +x "
        "end; n normal to it, away from it), its throw number and the conveying velocity of a particle on it "
        "(an event-driven point mass: stick, slide, flight, Coulomb friction, Newton restitution), at N points "
        "from end to end; where the flow splits or piles up, the residence time and, with a [screen], the "
        "fraction of particles that pass. The deck's working slope is the platform's static tilt plus its "
        "mounting angle. SI units and radians; world frame z up, the machine in the x-z plane.",
    )
    add_machine_options(parser)
    parser.add_argument(
        "--method", choices=METHODS, default="periodic", help="the steady state's route (default periodic: collocation, exact and fast)"
    )
    parser.add_argument("--points", type=int, metavar="N", help="deck points from end to end (default 21; 9 on a spatial machine)")
    parser.add_argument(
        "--across",
        type=int,
        metavar="M",
        help="spatial machines: deck points from side to side (default 3), "
        "each conveying in the deck's plane (t1 along the deck toward +x, t2 across it toward +y)",
    )
    parser.add_argument(
        "--placements",
        type=int,
        metavar="N",
        default=DEFAULT_PLACEMENTS,
        help=f"placement phases per deck point (default {DEFAULT_PLACEMENTS}): the particle is placed at rest at N phases "
        "over a period, each point reports the distinct motions reached (attractors) with their shares, and its conveying "
        "velocity is their share-weighted mean",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument(
        "--plot", metavar="FILE.png", type=FIGURE_FILE, help="the deck profile: throw number, conveying velocity and the local paths"
    )
    parser.set_defaults(run=run)


def profile_data(machine, profile, method: str, wall: float) -> dict:
    """The JSON object of a deck profile (SI, radians)."""
    deck, material = machine.deck, machine.material
    points = []
    for point, result in zip(profile.points, profile.conveying):
        h = point.harmonics
        points.append(
            {
                "position": point.position,
                "tangential": {"amplitude": h.tangential_amplitude, "phase": h.tangential_phase},
                "normal": {"amplitude": h.normal_amplitude, "phase": h.normal_phase},
                "ellipse": {"a": point.ellipse.a, "b": point.ellipse.b, "inclination": point.ellipse.alpha},
                "throw_number": point.throw_number,
                "regime": result.regime,
                "flight_fraction": result.flight_fraction,
                "conveying_velocity": result.conveying_velocity,
                "takeoff_phase": result.takeoff_phase,
                "landing_phase": result.landing_phase,
                "cycle": result.cycle,
                "landings_per_period": result.landings_per_period,
                "multistable": result.multistable,
                "attractors": [
                    {
                        "conveying_velocity": a.conveying_velocity,
                        "share": a.share,
                        "cycle": a.cycle,
                        "regime": a.regime,
                        "flight_fraction": a.result.flight_fraction,
                        "placement_phases": list(a.placement_phases),
                    }
                    for a in result.attractors
                ],
            }
        )
    screening = screening_data(machine, profile.screening)
    return {
        "deck": {
            "inclination": deck.inclination,
            "height": machine.deck_height,
            "length": machine.deck_length,
            "working_slope": profile.points[0].harmonics.inclination,
        },
        "material": {"friction": material.friction, "restitution": material.restitution, "particle_size": material.particle_size},
        "frequency": machine.drive.frequency,
        "method": method,
        "placements": profile.placements,
        "points": points,
        "multistable_points": [p["position"] for p in points if p["multistable"]],
        "mean_conveying_velocity": profile.mean_conveying_velocity,
        "splits": [{"position": split.position, "kind": split.kind} for split in profile.splits],
        "residence_time": profile.residence_time,
        "screening": screening,
        "wall_s": wall,
    }


def screening_data(machine, screening) -> Optional[dict]:
    """The JSON of a deck's screening of ``material.particle_size`` (:class:`~pneuvib.deck.deck_profile.Screening`), or None."""
    if screening is None:
        return None
    return {
        "passage_probability": screening.passage_probability,
        "landings": screening.landings,
        "passing_fraction": screening.passing_fraction,
        "aperture": machine.screen.aperture,
        "wire_diameter": machine.screen.wire_diameter,
    }


def run(args: argparse.Namespace) -> int:
    """Run the command; returns the exit code."""
    from pneuvib.deck.deck_profile import deck_profile
    from pneuvib.model.mobility import moves_in_plane
    from pneuvib.steady_state.methods import steady_state_of

    machine = machine_from_options(args)
    if not moves_in_plane(machine):
        return _run_spatial(args, machine)
    if args.across is not None:
        raise InputError("--across", args.across, "no value for a machine that moves in the x-z plane: its deck conveys along itself only")
    start = clock.perf_counter()
    steady = steady_state_of(machine, args.method)
    profile = deck_profile(machine, steady.period, 21 if args.points is None else args.points, args.placements)
    data = profile_data(machine, profile, steady.method, clock.perf_counter() - start)
    if args.plot:
        from pneuvib.plotting.deck_plot import plot_deck_profile

        plot_deck_profile(profile, args.plot)
    if args.json:
        print(json.dumps(data))
        return 0
    print(summary(data, machine_label(args), args.plot))
    return 0


def summary(data: dict, label: str, plot=None) -> str:
    """A readable table of the deck profile."""
    lines = [
        f"pneuvib convey: {label}",
        "deck frame: t along the deck, positive toward its +x end; n normal, away from it; world z up, x-z plane",
        f"deck working slope {math.degrees(data['deck']['working_slope']):.3f} deg, length {data['deck']['length'] * 1e3:.0f} mm; "
        f"material mu = {data['material']['friction']:g}, e = {data['material']['restitution']:g}; {data['method']} steady state",
        f"{data['placements']} placement phases per point; v is the share-weighted mean of the motions reached, "
        "* marks a multistable point",
        f"{'s [mm]':>8} {'A_t [mm]':>9} {'A_n [mm]':>9} {'throw':>6} {'regime':>13} {'flight':>7} {'v [mm/s]':>9}",
    ]
    for p in data["points"]:
        lines.append(
            f"{p['position'] * 1e3:8.1f} {p['tangential']['amplitude'] * 1e3:9.4f} {p['normal']['amplitude'] * 1e3:9.4f} "
            f"{p['throw_number']:6.2f} {p['regime']:>13} {p['flight_fraction']:7.2f} {p['conveying_velocity'] * 1e3:9.2f}"
            + (" *" if p["multistable"] else "")
        )
        if p["multistable"]:
            lines.append(
                " " * 10
                + "; ".join(
                    f"{a['conveying_velocity'] * 1e3:.2f} mm/s from {a['share'] * 100:.0f} % ({a['regime']})" for a in p["attractors"]
                )
            )
    lines.append(f"mean conveying velocity {data['mean_conveying_velocity'] * 1e3:.2f} mm/s")
    for split in data["splits"]:
        lines.append(f"the flow {'splits' if split['kind'] == 'split' else 'piles up'} at s = {split['position'] * 1e3:.1f} mm")
    if data["residence_time"] is not None:
        lines.append(f"residence time over the deck {data['residence_time']:.2f} s")
    else:
        lines.append("no residence time: the flow does not run one way over the whole deck")
    if data["screening"] is not None:
        s = data["screening"]
        lines.append(
            f"screening: p = {s['passage_probability']:.3f} per landing, {s['landings']:.1f} landings, "
            f"{s['passing_fraction'] * 100:.1f} % pass"
        )
    if plot:
        lines.append(f"plot written to {plot}")
    return "\n".join(lines)


def _run_spatial(args: argparse.Namespace, machine) -> int:
    """A spatial machine's deck: a grid of points along and across it, each conveying in the deck's plane."""
    from pneuvib.cli.machine_options import check_layout
    from pneuvib.deck.surface_motion import surface_positions, surface_profile
    from pneuvib.deck.surface_transport import deck_transport
    from pneuvib.steady_state.methods import steady_state_of

    check_layout(machine)
    positions = surface_positions(machine, 9 if args.points is None else args.points, 3 if args.across is None else args.across)
    start = clock.perf_counter()
    steady = steady_state_of(machine, args.method)
    method = steady.method
    points = surface_profile(machine, steady.period_poses(), positions, args.placements)
    transport = deck_transport(machine, points)
    screening = screening_data(machine, transport.screening)
    data = {
        "deck": {
            "inclination": machine.deck.inclination,
            "height": machine.deck_height,
            "length": machine.deck_length,
            "width": machine.platform.width,
            "working_slope": float(math.atan2(-points[0].harmonics.gravity[0], -points[0].harmonics.gravity[2])),
        },
        "material": {
            "friction": machine.material.friction,
            "restitution": machine.material.restitution,
            "particle_size": machine.material.particle_size,
        },
        "frequency": machine.drive.frequency,
        "method": method,
        "placements": args.placements,
        "points": [
            {
                "position": point.position.tolist(),
                "amplitude": np.abs(point.harmonics.coefficients).tolist(),
                "phase": np.angle(point.harmonics.coefficients).tolist(),
                "throw_number": point.throw_number,
                "regime": point.conveying.regime,
                "flight_fraction": point.conveying.flight_fraction,
                "cycle": point.conveying.cycle,
                "landings_per_period": point.conveying.landings_per_period,
                "conveying_velocity": np.asarray(point.conveying.conveying_velocity).tolist(),
                "multistable": point.conveying.multistable,
                "attractors": [
                    {
                        "share": a.share,
                        "regime": a.regime,
                        "cycle": a.cycle,
                        "conveying_velocity": np.asarray(a.conveying_velocity).tolist(),
                        "placement_phases": list(a.placement_phases),
                    }
                    for a in point.conveying.attractors
                ],
            }
            for point in points
        ],
        "multistable_points": [point.position.tolist() for point in points if point.conveying.multistable],
        "mean_conveying_velocity": transport.mean_velocity.tolist(),
        "splits": [{"position": split.position, "kind": split.kind} for split in transport.splits],
        "residence_time": transport.residence_time,
        "residence_times": transport.residence_times.tolist(),
        "exits": transport.exits.tolist(),
        "screening": screening,
        "wall_s": clock.perf_counter() - start,
    }
    if args.plot:
        from pneuvib.plotting.deck_plot import plot_surface_deck

        plot_surface_deck(points, machine.deck_length, machine.platform.width, args.plot)
    if args.json:
        print(json.dumps(data))
        return 0
    lines = [
        f"pneuvib convey (spatial): {machine_label(args)}",
        "deck frame: t1 along the deck toward its +x end, t2 across it toward +y, n normal, away from it; world z up",
        f"deck slope {math.degrees(machine.deck.inclination):.3f} deg on the platform, {machine.deck_length * 1e3:.0f} x "
        f"{machine.platform.width * 1e3:.0f} mm; material mu = {machine.material.friction:g}, e = {machine.material.restitution:g}; "
        f"{method} steady state; {data['wall_s']:.1f} s",
        f"{'s [mm]':>8} {'w [mm]':>8} {'A_t1':>7} {'A_t2':>7} {'A_n':>7} {'throw':>6} {'regime':>13} {'flight':>7} {'v_t1 [mm/s]':>11} {'v_t2 [mm/s]':>11}",
    ]
    for point in points:
        amplitude = np.abs(point.harmonics.coefficients) * 1e3
        lines.append(
            f"{point.position[0] * 1e3:8.1f} {point.position[1] * 1e3:8.1f} {amplitude[0]:7.3f} {amplitude[1]:7.3f} {amplitude[2]:7.3f} "
            f"{point.throw_number:6.2f} {point.conveying.regime:>13} {point.conveying.flight_fraction:7.2f} "
            f"{point.conveying.conveying_velocity[0] * 1e3:11.2f} {point.conveying.conveying_velocity[1] * 1e3:11.2f}"
            + (" *" if point.conveying.multistable else "")
        )
    lines.append(
        f"mean conveying velocity: ({data['mean_conveying_velocity'][0] * 1e3:.2f}, {data['mean_conveying_velocity'][1] * 1e3:.2f}) mm/s"
    )
    for split in data["splits"]:
        lines.append(f"the flow {'splits' if split['kind'] == 'split' else 'piles up'} at s = {split['position'] * 1e3:.1f} mm")
    if data["residence_time"] is not None:
        lines.append(
            f"residence time over the deck {data['residence_time']:.2f} s, the lanes' mean "
            f"({min(data['residence_times']):.2f} to {max(data['residence_times']):.2f} s)"
        )
    else:
        lines.append("no residence time: the flow does not run one way over the whole deck")
    if screening is not None:
        lines.append(
            f"screening: p = {screening['passage_probability']:.3f} per landing, {screening['landings']:.1f} landings "
            f"(the lanes' mean), {screening['passing_fraction'] * 100:.1f} % pass"
        )
    if args.plot:
        lines.append(f"plot written to {args.plot}")
    print("\n".join(lines))
    return 0
