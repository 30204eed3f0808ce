"""``pneuvib screen``: a feed screened on the deck: the products, the partition curve, the efficiency and the capacity."""

from __future__ import annotations

import argparse
import json
import time as clock

import numpy as np

from pneuvib.cli.machine_options import add_feed_option, add_machine_options, machine_label, machine_with_feed
from pneuvib.cli.output_paths import FIGURE_FILE
from pneuvib.deck.placement_ensemble import DEFAULT_PLACEMENTS
from pneuvib.deck.screening import DEFAULT_TARGET_RECOVERY
from pneuvib.exceptions import InputError
from pneuvib.optimisation.screening_goal import DISCHARGE_DEPTH_RATIO
from pneuvib.steady_state.methods import METHODS


def add_parser(subparsers) -> None:
    """Register the command."""
    parser = subparsers.add_parser(
        "screen",
        help="a feed of mixed sizes screened on the deck: products, partition curve, d50, efficiency, capacity and the bed",
        description="The machine's [feed] (a sieve analysis at a feed rate) screened through its [screen] along the deck: "
        "each size class's passage by a kinetic model (Ferrara et al. 1988: first order in a thin bed, one layer at the mesh "
        "in a crowded one; the fines stratified to the mesh, Soldinger 1999; Gaudin's passage probability per landing), the "
        "trials from the particle model's landings at each deck point (its placement ensemble); the bed's depth and mass "
        "flow along the deck and its holdup; the partition curve, d50, imperfection, efficiency (Wills: undersize recovery "
        "times oversize recovery) and the capacity, the largest feed rate that recovers --target-recovery of the fines. "
        "Where the flow does not run one way over the deck it does not cross it: no products and no capacity. "
        "SI units; world frame z up, the machine in the x-z plane.",
    )
    add_machine_options(parser)
    add_feed_option(parser)
    parser.add_argument(
        "--method", choices=METHODS, default="periodic", help="the steady state's route (default periodic: collocation, exact and fast)"
    )
    parser.add_argument("--points", type=int, metavar="N", help="deck points from end to end (default 21; 9 on a spatial machine)")
    parser.add_argument(
        "--across",
        type=int,
        metavar="M",
        help="spatial machines: deck points from side to side (default 3), the feed screened along the streamlines "
        "of the conveying velocity from each",
    )
    parser.add_argument(
        "--placements",
        type=int,
        metavar="N",
        default=DEFAULT_PLACEMENTS,
        help=f"placement phases per deck point (default {DEFAULT_PLACEMENTS})",
    )
    parser.add_argument(
        "--target-recovery",
        type=float,
        metavar="R",
        default=DEFAULT_TARGET_RECOVERY,
        help=f"the undersize recovery the capacity keeps (default {DEFAULT_TARGET_RECOVERY})",
    )
    parser.add_argument(
        "--stratification",
        type=float,
        metavar="S",
        default=1.0,
        help="1 (default): the fines stratify to the mesh ahead of the coarse; 0: the bed stays mixed through its depth",
    )
    parser.add_argument(
        "--loaded",
        action="store_true",
        help="the machine loaded by its own bed: the holdup along the deck, weighted by its share of time on the deck, "
        "lumped on the platform, solved to a fixed point; the loaded ellipse is reported beside the empty one and the "
        "products are the loaded machine's",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument(
        "--plot",
        metavar="FILE.png",
        type=FIGURE_FILE,
        help="the feed's and products' size distributions, the partition curve, and the bed's depth and velocity along the deck",
    )
    parser.set_defaults(run=run)


def _product(result, rates) -> dict:
    """A product's (or the feed's) rate, its classes and its cumulative passing at the sieve sizes."""
    classes = result.classes
    total = float(rates.sum())
    cumulative = [0.0] + [float(x) for x in (rates.cumsum() / total if total > 0 else rates * 0.0)]
    return {
        "mass_flow": total,
        "sizes": [float(classes.lower[0])] + [float(x) for x in classes.upper],
        "passing": cumulative,
        "classes": [
            {"lower": float(lo), "upper": float(hi), "size": float(d), "mass_flow": float(rate)}
            for lo, hi, d, rate in zip(classes.lower, classes.upper, classes.sizes, rates)
        ],
    }


def screen_data(machine, result, method: str, placements: int, wall: float) -> dict:
    """The JSON object of a screened feed (SI)."""
    feed = machine.feed
    crosses = result.crosses
    return {
        "feed": {
            **_product(result, result.feed),
            "bulk_density": feed.bulk_density,
            "particle_density": feed.particle_density,
        },
        "screen": {
            "aperture": machine.screen.aperture,
            "wire_diameter": machine.screen.wire_diameter,
            "open_area": machine.screen.open_fraction,
        },
        "deck": {"length": machine.deck_length, "width": machine.deck_width, "inclination": machine.deck.inclination},
        "method": method,
        "placements": placements,
        "crosses": crosses,
        "reason": result.reason,
        "undersize": _product(result, result.undersize) if crosses else None,
        "oversize": _product(result, result.oversize) if crosses else None,
        "partition": (
            [{"size": float(d), "to_oversize": float(t)} for d, t in zip(result.classes.sizes, result.to_oversize)] if crosses else None
        ),
        "d50": result.d50,
        "imperfection": result.imperfection,
        "undersize_recovery": result.undersize_recovery,
        "oversize_recovery": result.oversize_recovery,
        "efficiency": result.efficiency,
        "capacity": result.capacity,
        "target_recovery": result.target_recovery,
        "bed": [
            {
                "position": b.position,
                "depth": b.depth,
                "mass_flow": b.mass_flow,
                "conveying_velocity": b.conveying_velocity,
                "regime": b.regime,
            }
            for b in result.bed
        ],
        "holdup": result.holdup,
        "trials": result.trials,
        "discharge_depth": result.discharge_depth,
        "discharge_depth_rule": DISCHARGE_DEPTH_RATIO * machine.screen.aperture,
        "wall_s": wall,
    }


def run(args: argparse.Namespace) -> int:
    """Run the command; returns the exit code."""
    from pneuvib.deck.deck_profile import deck_profile
    from pneuvib.deck.screening import ScreeningModel
    from pneuvib.model.mobility import moves_in_plane
    from pneuvib.steady_state.methods import steady_state_of

    machine = machine_with_feed(args)
    model = ScreeningModel(machine, stratification=args.stratification)
    start = clock.perf_counter()
    if not moves_in_plane(machine):
        return _run_spatial(args, machine, model, start)
    if args.across is not None:
        raise InputError("--across", args.across, "no value for a machine that moves in the x-z plane: its deck conveys along itself only")
    points = 21 if args.points is None else args.points
    if args.loaded:
        from pneuvib.deck.screening import screen_loaded

        loaded = screen_loaded(
            machine, args.method, points, args.placements, target_recovery=args.target_recovery, stratification=args.stratification
        )
        (result, profile), steady, empty_steady = loaded.loaded, loaded.loaded_steady, loaded.empty_steady
    else:
        steady = empty_steady = steady_state_of(machine, args.method)
        profile = deck_profile(machine, steady.period, points, args.placements)
        result = model.screen_profile(profile, target_recovery=args.target_recovery)
    data = screen_data(machine, result, steady.method, profile.placements, clock.perf_counter() - start)
    data["ellipse"] = empty_steady.ellipse.as_dict()
    data["loaded"] = None
    if args.loaded:
        empty, _ = loaded.empty
        load = loaded.machine.load
        ellipse = steady.ellipse.as_dict()
        data["loaded"] = {
            "load": None if load is None else {"mass": load.mass, "x": load.x, "z": load.z, "inertia": load.inertia},
            "ellipse": ellipse,
            "change": {key: ellipse[key] / data["ellipse"][key] - 1.0 for key in ("a", "b", "xa", "za")},
            "iterations": loaded.iterations,
            "empty": {"capacity": empty.capacity, "efficiency": empty.efficiency, "holdup": empty.holdup, "d50": empty.d50},
        }
    return _report(args, data, result, profile)


def _report(args: argparse.Namespace, data: dict, result, along) -> int:
    """Draw ``--plot`` (the bed along the deck of ``along``: a deck profile or a spatial deck's line),
    then print the JSON or the summary; the exit code."""
    if args.plot:
        from pneuvib.plotting.screen_plot import plot_screening

        plot_screening(result, along, args.plot)
    if args.json:
        print(json.dumps(data))
        return 0
    print(summary(data, machine_label(args) + ("" if args.feed is None else f"; feed {args.feed}"), args.plot))
    return 0


def _run_spatial(args: argparse.Namespace, machine, model, start: float) -> int:
    """A spatial machine's deck: its grid of points along and across it, the feed screened along
    the streamlines of its conveying velocity (:meth:`ScreeningModel.screen_surface`)."""
    from pneuvib.cli.machine_options import check_layout
    from pneuvib.deck.surface_motion import deck_line, surface_positions, surface_profile
    from pneuvib.deck.surface_transport import deck_transport
    from pneuvib.steady_state.methods import steady_state_of

    if args.loaded:
        raise InputError("--loaded", True, "a planar machine: a spatial deck's bed as a load on its platform is to come")
    check_layout(machine)
    positions = surface_positions(machine, 9 if args.points is None else args.points, 3 if args.across is None else args.across)
    steady = steady_state_of(machine, args.method)
    points = surface_profile(machine, steady.period_poses(), positions, args.placements)
    transport = deck_transport(machine, points)
    line = deck_line(points)
    result = model.screen_surface(transport, line.positions, target_recovery=args.target_recovery)
    data = screen_data(machine, result, steady.method, args.placements, clock.perf_counter() - start)
    data["ellipse"] = steady.ellipse.as_dict()
    data["loaded"] = None
    data["lanes"] = {"count": len(np.unique(positions[:, 1])), "residence_times": transport.residence_times.tolist()}
    return _report(args, data, result, line)


def summary(data: dict, label: str, plot=None) -> str:
    """A readable report of the screened feed."""
    feed, screen = data["feed"], data["screen"]
    lines = [
        f"pneuvib screen: {label}",
        f"feed {feed['mass_flow']:.4g} kg/s ({feed['mass_flow'] * 3.6:.3g} t/h), {feed['sizes'][0] * 1e3:g}-{feed['sizes'][-1] * 1e3:g} mm "
        f"in {len(feed['classes'])} classes; mesh {screen['aperture'] * 1e3:g} mm, wire {screen['wire_diameter'] * 1e3:g} mm, "
        f"open area {screen['open_area'] * 100:.1f} %; deck {data['deck']['length'] * 1e3:.0f} x {data['deck']['width'] * 1e3:.0f} mm; "
        f"{data['method']} steady state, {data['placements']} placements a point",
    ]
    if not data["crosses"]:
        lines.append(f"no products: {data['reason']}")
    else:
        lines.append(f"{'size [mm]':>10} {'feed [kg/s]':>12} {'under [kg/s]':>13} {'over [kg/s]':>12} {'to oversize':>12}")
        for f, u, o, p in zip(feed["classes"], data["undersize"]["classes"], data["oversize"]["classes"], data["partition"]):
            lines.append(
                f"{f['size'] * 1e3:10.2f} {f['mass_flow']:12.4g} {u['mass_flow']:13.4g} {o['mass_flow']:12.4g} {p['to_oversize']:12.3f}"
            )
        d50 = "none (the partition curve does not cross 0.5)" if data["d50"] is None else f"{data['d50'] * 1e3:.2f} mm"
        imperfection = "" if data["imperfection"] is None else f", imperfection {data['imperfection']:.3f}"
        lines.append(f"d50 {d50}{imperfection}")
        lines.append(
            f"undersize recovery {data['undersize_recovery']:.4f}, oversize recovery {data['oversize_recovery']:.4f}, "
            f"efficiency {data['efficiency']:.4f}"
        )
        capacity = data["capacity"]
        lines.append(
            f"capacity at {data['target_recovery']:g} recovery: {capacity:.4g} kg/s ({capacity * 3.6:.3g} t/h)"
            + (f" ({data['reason']})" if data["reason"] else "")
        )
        depths = [b["depth"] for b in data["bed"]]
        crowded = sum(b["regime"] == "crowded" for b in data["bed"])
        lines.append(
            f"bed depth {min(depths) * 1e3:.1f}-{max(depths) * 1e3:.1f} mm, crowded at {crowded} of {len(depths)} points; "
            f"holdup {data['holdup']:.3g} kg; {data['trials']:.0f} trials at the mesh over the deck"
        )
        if data["discharge_depth"] > data["discharge_depth_rule"]:
            lines.append(
                f"warning: the bed at the discharge end is {data['discharge_depth'] * 1e3:.0f} mm deep, beyond 4 x the aperture "
                f"({data['discharge_depth_rule'] * 1e3:.0f} mm, the sizing rule of thumb): a bed that deep screens worse than the model says"
            )
    lanes = data.get("lanes")
    if lanes is not None and lanes["residence_times"]:
        times = lanes["residence_times"]
        lines.append(
            f"screened along {lanes['count']} lanes across the deck (the streamlines of its conveying velocity), "
            f"residence {min(times):.2f} to {max(times):.2f} s"
        )
    e = data["ellipse"]
    lines.append(f"CM ellipse, empty: a = {e['a'] * 1e3:.4f} mm, b = {e['b'] * 1e3:.4f} mm, alpha = {e['alpha_deg']:.2f} deg")
    if data["loaded"] is not None:
        loaded = data["loaded"]
        if loaded["load"] is None:
            lines.append("loaded: no bed on the deck (the flow does not cross it)")
        else:
            load, e = loaded["load"], loaded["ellipse"]
            change = loaded["change"]
            lines.append(
                f"CM ellipse, loaded by its bed ({load['mass']:.3g} kg on the deck at x = {load['x'] * 1e3:+.0f} mm, "
                f"{loaded['iterations']} steady states): a = {e['a'] * 1e3:.4f} mm ({change['a'] * 100:+.1f} %), "
                f"b = {e['b'] * 1e3:.4f} mm ({change['b'] * 100:+.1f} %); the figures above are the loaded machine's "
                f"(empty: capacity {loaded['empty']['capacity']:.4g} kg/s, holdup {loaded['empty']['holdup']:.3g} kg)"
            )
    if plot:
        lines.append(f"plot written to {plot}")
    return "\n".join(lines)
