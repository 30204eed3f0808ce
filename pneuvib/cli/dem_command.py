"""``pneuvib dem``: the bed of material on the deck by DEM (LIGGGHTS), driven by the machine's steady state."""

from __future__ import annotations

import argparse
import json
import math
import time as clock
from pathlib import Path

from pneuvib.cli.machine_options import add_feed_option, add_machine_options, machine_label, machine_with_feed
from pneuvib.cli.output_paths import output_path
from pneuvib.cli.progress_report import ProgressReport
from pneuvib.dem.dem_profile import DEFAULT_DURATION, DEFAULT_PARTICLES, DEFAULT_POINTS
from pneuvib.steady_state.methods import METHODS


def add_parser(subparsers) -> None:
    """Register the command."""
    parser = subparsers.add_parser(
        "dem",
        help="the bed of material on the deck by the discrete element method (LIGGGHTS), driven by the steady state",
        description="A periodic cell of the deck at each of --points deck points over the deck or its --window, each a "
        "layer of --particles spheres simulated by LIGGGHTS for --duration of machine time in the deck point's own "
        "frame (the point's steady motion as gravity minus the deck's acceleration; the deck's rotation left out, as "
        "in the particle model): Hertz contacts, Coulomb friction, rolling resistance (material.rolling_friction) and "
        "collisions between particles. Out come the conveying velocity profile beside the particle model's placement "
        "ensemble at the same points, the bed's depth, and the bed's load on the deck (mean and first harmonic). "
        "Needs Debian's liggghts (apt-get install liggghts). SI units; world frame z up, the machine in the x-z plane.",
    )
    add_machine_options(parser)
    add_feed_option(parser)
    parser.add_argument("--method", choices=METHODS, default="periodic", help="the steady state's route (default periodic)")
    parser.add_argument(
        "--particles", type=int, metavar="N", default=DEFAULT_PARTICLES, help=f"particles in each cell (default {DEFAULT_PARTICLES})"
    )
    parser.add_argument(
        "--duration",
        type=float,
        metavar="S",
        default=DEFAULT_DURATION,
        help=f"machine time in each cell [s] (default {DEFAULT_DURATION:g})",
    )
    parser.add_argument("--window", metavar="LO:HI", help="deck coordinates from the deck's centre [m] (default: the whole deck)")
    parser.add_argument(
        "--points", type=int, metavar="N", default=DEFAULT_POINTS, help=f"cells along the window (default {DEFAULT_POINTS})"
    )
    parser.add_argument(
        "--cell",
        type=float,
        metavar="S",
        help="the cells' side [m]: the particles stacked in as many layers as they need, a bed (default: a thin layer, "
        "the particles 3 diameters apart in one layer)",
    )
    parser.add_argument(
        "--coupled",
        action="store_true",
        help="co-simulate: the bed's load on the deck (mean and first harmonic) acts on the platform in the periodic "
        "orbit, exchanged with DEM to a fixed point; the loaded ellipse beside the empty one and the added-mass estimate",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument(
        "--save", metavar="DIR", type=output_path(folder=True), help="write dem.json into DIR (marked partial when interrupted)"
    )
    parser.set_defaults(run=run)


def dem_data(machine, profile, ensembles, method: str, wall: float) -> dict:
    """The JSON object of a DEM profile (SI)."""
    load = profile.deck_load() if profile.cells else None
    return {
        "engine": profile.engine,
        "particles": profile.particles,
        "duration": profile.duration,
        "method": method,
        "material": {
            "diameter": profile.cells[0].cell.material.diameter if profile.cells else machine.material.particle_size,
            "friction": machine.material.friction,
            "restitution": profile.cells[0].cell.material.restitution if profile.cells else machine.material.restitution,
            "youngs_modulus": machine.material.youngs_modulus,
            "poisson_ratio": machine.material.poisson_ratio,
            "rolling_friction": machine.material.rolling_friction,
        },
        "profile": [
            {
                "position": result.cell.position,
                "conveying_velocity": result.conveying_velocity,
                "bed_depth": profile.bed_depth(result),
                "particle_model_velocity": ensemble.conveying_velocity,
                "throw_number": result.cell.harmonics.throw_number,
                "period_velocities": result.period_velocities.tolist(),
                "passage": result.passage if result.cell.aperture else None,
                "engine_wall_s": result.wall_s,
                "steps": result.steps,
            }
            for result, ensemble in zip(profile.cells, ensembles)
        ],
        "mean_conveying_velocity": profile.mean_conveying_velocity,
        "passage": profile.passage(),
        "deck_load": load,
        "bed_weight": profile.bed_weight() if profile.cells else None,
        "partial": profile.partial,
        "cells": {"planned": profile.planned, "run": len(profile.cells)},
        "wall_s": wall,
    }


def coupled_data(coupled) -> dict:
    """The co-simulation's JSON: the empty, coupled and added-mass ellipses and the exchanges."""
    empty, loaded = coupled.empty.ellipse.as_dict(), coupled.coupled.ellipse.as_dict()
    return {
        "empty": empty,
        "coupled": loaded,
        "added_mass": None if coupled.added_mass is None else coupled.added_mass.ellipse.as_dict(),
        "change": {key: loaded[key] / empty[key] - 1.0 for key in ("a", "b", "xa", "za")},
        "exchanges": coupled.exchanges,
        "changes": list(coupled.changes),
        "settled": coupled.settled,
        "mean_tilt": {"empty": float(coupled.empty.samples[:, 2].mean()), "coupled": float(coupled.coupled.samples[:, 2].mean())},
    }


def run(args: argparse.Namespace) -> int:
    """Run the command; returns the exit code."""
    from pneuvib.deck.particle_model import ParticleModel
    from pneuvib.deck.placement_ensemble import placement_ensemble
    from pneuvib.dem.dem_profile import dem_profile
    from pneuvib.dem.liggghts_engine import LiggghtsEngine
    from pneuvib.exceptions import InvalidParameterError, RunInterruptedError
    from pneuvib.steady_state.methods import steady_ellipse

    window = None
    if args.window is not None:
        try:
            window = tuple(float(part) for part in args.window.split(":"))
            assert len(window) == 2 and all(math.isfinite(x) for x in window) and window[0] <= window[1]
        except (ValueError, AssertionError):
            raise InvalidParameterError("--window", args.window, "LO:HI deck coordinates [m] with LO <= HI, e.g. -0.2:0.2") from None
    machine = machine_with_feed(args)
    engine = LiggghtsEngine()  # the install hint, before any work, when it is missing
    start = clock.perf_counter()
    coupled = None
    options = dict(
        particles=args.particles, duration=args.duration, window=window, points=args.points, cell=args.cell, progress=ProgressReport()
    )
    if args.coupled:
        from pneuvib.dem.coupling import coupled_orbit

        if args.method != "periodic":
            raise InvalidParameterError(
                "--method", args.method, "periodic with --coupled: the bed's load is exchanged on the periodic orbit"
            )
        coupled = coupled_orbit(machine, engine, **options)
        profile, method = coupled.profile, "periodic"
    else:
        steady = steady_ellipse(machine, args.method)
        profile, method = dem_profile(machine, steady.period, engine, **options), steady.method
    ensembles = [
        placement_ensemble(ParticleModel(result.cell.material.friction, result.cell.material.restitution), result.cell.harmonics)
        for result in profile.cells
    ]  # the particle model with the DEM's own μ and e
    data = dem_data(machine, profile, ensembles, method, clock.perf_counter() - start)
    data["coupled"] = None if coupled is None else coupled_data(coupled)
    if args.save:
        from pneuvib.atomic_file import atomic_path

        folder = Path(args.save)
        folder.mkdir(parents=True, exist_ok=True)
        with atomic_path(folder / "dem.json", marked_partial=profile.partial) as temporary:
            temporary.write_text(json.dumps(data, indent=2))
    if profile.partial:
        raise RunInterruptedError(
            len(profile.cells),
            profile.planned,
            2,
            "deck cells",
            "what was finished is kept" + (f" in {args.save}, marked partial" if args.save else ""),
        )
    if args.json:
        print(json.dumps(data))
        return 0
    print(summary(data, machine_label(args) + ("" if args.feed is None else f"; feed {args.feed}")))
    return 0


def summary(data: dict, label: str) -> str:
    """A readable table of the DEM profile."""
    m = data["material"]
    lines = [
        f"pneuvib dem: {label}",
        f"engine {data['engine']}: {data['particles']} particles a cell, {data['duration']:.3g} s of machine time; d = "
        f"{m['diameter'] * 1e3:g} mm, mu = {m['friction']:g}, e = {m['restitution']:g}, E = {m['youngs_modulus']:.3g} Pa, "
        f"rolling {m['rolling_friction']:g}; {data['method']} steady state",
        "deck frame: t along the deck toward its +x end, n normal to it; each cell a periodic patch at its deck point",
        f"{'s [mm]':>8} {'throw':>6} {'v DEM [mm/s]':>13} {'v particle [mm/s]':>18} {'bed [mm]':>9} {'engine [s]':>11}",
    ]
    for p in data["profile"]:
        lines.append(
            f"{p['position'] * 1e3:8.1f} {p['throw_number']:6.2f} {p['conveying_velocity'] * 1e3:13.2f} "
            f"{p['particle_model_velocity'] * 1e3:18.2f} {p['bed_depth'] * 1e3:9.3f} {p['engine_wall_s']:11.1f}"
        )
    if data["mean_conveying_velocity"] is not None:
        lines.append(f"mean conveying velocity {data['mean_conveying_velocity'] * 1e3:.2f} mm/s")
    if data.get("coupled") is not None:
        c = data["coupled"]
        e0, e1, lump = c["empty"], c["coupled"], c["added_mass"]
        lines.append(
            f"co-simulated ({c['exchanges']} exchange(s) with the periodic orbit"
            + ("" if c["settled"] else f", not settled: the last moved it by {c['changes'][-1] * 100:.2f} %, the DEM's scatter")
            + f"): a {e0['a'] * 1e3:.4f} -> {e1['a'] * 1e3:.4f} mm "
            f"({c['change']['a'] * 100:+.2f} %), b {e0['b'] * 1e3:.4f} -> {e1['b'] * 1e3:.4f} mm ({c['change']['b'] * 100:+.2f} %)"
            + ("" if lump is None else f"; the bed as a lump (added mass): a {lump['a'] * 1e3:.4f} mm, b {lump['b'] * 1e3:.4f} mm")
        )
    if data["passage"] is not None:
        lines.append(
            "through the mesh: "
            + ", ".join(
                f"{p['fraction'] * 100:.1f} % of the {p['size'] * 1e3:.2f} mm particles"
                for p in data["passage"]
                if p["fraction"] is not None
            )
            + f" in {data['duration']:.3g} s"
        )
    load = data["deck_load"]
    if load is not None:
        force, moment = load["force"], load["moment"]
        lines.append(
            f"the bed's load on the deck: normal {force['mean'][1]:+.4g} N mean (its weight {data['bed_weight']:.4g} N) "
            f"± {force['amplitude'][1]:.3g} N at the drive frequency, tangential {force['mean'][0]:+.3g} ± {force['amplitude'][0]:.3g} N; "
            f"moment about y {moment['mean']:+.3g} ± {moment['amplitude']:.3g} N m"
        )
    return "\n".join(lines)
