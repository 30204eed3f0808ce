"""``pneuvib dem``: the bed of material on the deck by DEM (LIGGGHTS), driven by the machine's steady state."""

from __future__ import annotations

import argparse
import json
import math
import time as clock
from pathlib import Path

import numpy as np

from pneuvib.cli.machine_options import add_feed_option, add_machine_options, machine_label, machine_with_feed
from pneuvib.cli.output_paths import output_path
from pneuvib.cli.progress_report import ProgressReport
from pneuvib.dem.dem_profile import DEFAULT_DURATION, DEFAULT_PARTICLES, DEFAULT_POINTS
from pneuvib.dem.dem_strip import DEFAULT_BINS, FILLS, FRAMES, kinetic_passage, model_profile
from pneuvib.steady_state.methods import METHODS


def add_parser(subparsers) -> None:
    """Register the command."""
    parser = subparsers.add_parser(
        "dem",
        help="the bed of material on the deck by the discrete element method (LIGGGHTS), driven by the steady state",
        description="The bed on the deck by LIGGGHTS, driven by the machine's steady state. --geometry cells (the "
        "default): a periodic patch at each of --points deck points over the deck or its --window, each a layer of "
        "--particles spheres in the deck point's own frame (the point's steady motion as gravity minus the deck's "
        "acceleration; the deck's rotation left out, as in the particle model). --geometry strip: a strip of the deck, "
        "periodic across its --width, in the deck's own frame with that frame's exact body forces (translation and "
        "rotation), fed at its feed end at the [feed]'s rate and size classes or laid with a layer, the screen's wires "
        "a mesh, and the particles through it and over the discharge end counted per size class. Hertz contacts, "
        "Coulomb friction, rolling resistance (material.rolling_friction) and collisions between particles. Out come "
        "the conveying velocity profile beside the particle model's at the same points, the bed's depth, the passage "
        "per size class (beside the kinetic model's on a whole fed deck) and the bed's load on the deck (mean and "
        "first harmonic). Needs Debian's liggghts (apt-get install liggghts). SI units; world frame z up.",
    )
    add_machine_options(parser)
    add_feed_option(parser)
    parser.add_argument("--method", choices=METHODS, default="periodic", help="the steady state's route (default periodic)")
    parser.add_argument(
        "--geometry",
        choices=("cells", "strip"),
        help="cells: a periodic patch at each of --points deck points, each in its point's own frame (a planar machine's "
        "default); strip (a spatial machine's default): "
        "a strip of the deck over the whole deck or its --window, periodic across its --width, in the deck's own frame "
        "(its translation and rotation exact, as that frame's body forces), fed at its feed end at the [feed]'s rate or laid with a layer (--fill)",
    )
    parser.add_argument(
        "--particles",
        type=int,
        metavar="N",
        help=f"cells: particles in each cell (default {DEFAULT_PARTICLES}); strip: the layer's particles (default a thin layer "
        "over the strip), or the most fed (default: no limit)",
    )
    parser.add_argument(
        "--duration",
        type=float,
        metavar="S",
        default=DEFAULT_DURATION,
        help=f"machine time simulated [s] (default {DEFAULT_DURATION:g})",
    )
    parser.add_argument("--window", metavar="LO:HI", help="deck coordinates from the deck's centre [m] (default: the whole deck)")
    parser.add_argument(
        "--points",
        type=int,
        metavar="N",
        help=f"cells along the window (default {DEFAULT_POINTS}), or the strip's bins along it (default {DEFAULT_BINS})",
    )
    parser.add_argument(
        "--cell",
        type=float,
        metavar="S",
        help="the cells' side [m]: the particles stacked in as many layers as they need, a bed (default: a thin layer, "
        "the particles 3 diameters apart in one layer)",
    )
    parser.add_argument(
        "--fill",
        choices=FILLS,
        help="the strip's particles: feed (at the feed end at the [feed]'s rate, its classes of 1 mm and more; the default "
        "with a [feed]) or layer (laid over the strip at the start; the default without)",
    )
    parser.add_argument(
        "--width", type=float, metavar="W", help="the strip's width across the deck [m] (default 6 of the largest particle diameters)"
    )
    parser.add_argument(
        "--coupled",
        action="store_true",
        help="co-simulate: the bed's load on the deck (mean and first harmonic) acts on the platform in the periodic "
        "orbit, exchanged with DEM to a fixed point; the loaded ellipse beside the empty one and the added-mass estimate",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument(
        "--save",
        metavar="DIR",
        type=output_path(folder=True),
        help="write dem.json into DIR (marked partial when interrupted), and for a strip the particles over the run's last "
        "periods, particles.npz, for pneuvib view --dem DIR",
    )
    parser.set_defaults(run=run)


def material_data(machine, material) -> dict:
    """The DEM's particles and contacts (SI)."""
    return {
        "diameter": material.diameter,
        "friction": material.friction,
        "restitution": material.restitution,
        "youngs_modulus": material.youngs_modulus,
        "poisson_ratio": material.poisson_ratio,
        "rolling_friction": material.rolling_friction,
    }


def particle_model(material, across: bool = False):
    """The particle model with the DEM's own μ and e (the surface model for a deck that moves
    ``across`` too), and its placement ensemble at harmonics."""
    from pneuvib.deck.particle_model import ParticleModel
    from pneuvib.deck.placement_ensemble import placement_ensemble
    from pneuvib.deck.surface_particle_model import SurfaceParticleModel

    model = (SurfaceParticleModel if across else ParticleModel)(material.friction, material.restitution)
    return lambda harmonics: placement_ensemble(model, harmonics)


def dem_data(machine, profile, method: str, wall: float) -> dict:
    """The JSON object of a DEM profile of cells (SI)."""
    from pneuvib.dem.dem_profile import dem_material

    material = profile.cells[0].cell.material if profile.cells else dem_material(machine)
    ensemble = particle_model(material, profile.across)
    return {
        "engine": profile.engine,
        "geometry": "cells",
        "particles": profile.particles,
        "duration": profile.duration,
        "method": method,
        "material": material_data(machine, material),
        "profile": [
            {
                "position": result.cell.position,
                "conveying_velocity": result.conveying_velocity,
                "bed_depth": profile.bed_depth(result),
                "particle_model_velocity": np.asarray(ensemble(result.cell.harmonics).conveying_velocity).tolist(),
                "throw_number": result.cell.harmonics.throw_number,
                "period_velocities": result.period_velocities.tolist(),
                "passage": result.passage if result.cell.aperture else None,
                "engine_wall_s": result.wall_s,
                "steps": result.steps,
            }
            for result in profile.cells
        ],
        "mean_conveying_velocity": profile.mean_conveying_velocity,
        "passage": profile.passage(),
        "deck_load": profile.deck_load() if profile.cells else None,
        "bed_weight": profile.bed_weight() if profile.cells else None,
        "partial": profile.partial,
        "cells": {"planned": profile.planned, "run": len(profile.cells)},
        "wall_s": wall,
    }


def strip_data(machine, profile, period, method: str, wall: float) -> dict:
    """The JSON object of a DEM strip (SI): the contract keys of ``pneuvib dem --json``, the strip's
    own under ``strip``; a fed strip's passage beside the kinetic model's over the same length."""
    strip, result = profile.strip, profile.result
    velocity, mass, depth = profile.bins()
    model, throws = model_profile(machine, period, profile.positions, strip.material)
    kinetic = kinetic_passage(machine, period, strip) if profile.fill == "feed" else None
    steps_each = result.steps // max(1, len(result.period_velocities)) if len(result.period_velocities) else 0
    return {
        "engine": profile.engine,
        "geometry": "strip",
        "particles": profile.particles,
        "duration": profile.duration,
        "method": method,
        "material": material_data(machine, strip.material),
        "profile": [
            {
                "position": float(s),
                "conveying_velocity": None if not np.isfinite(v) else float(v),
                "bed_depth": float(d),
                "mass": float(m),
                "particle_model_velocity": float(u),
                "throw_number": float(throw),
                "period_velocities": [None if not np.isfinite(x) else float(x) for x in result.period_velocities[:, k]],
            }
            for k, (s, v, d, m, u, throw) in enumerate(zip(profile.positions, velocity, depth, mass, model, throws))
        ],
        "mean_conveying_velocity": profile.mean_conveying_velocity,
        "passage": profile.passage(kinetic),
        "deck_load": profile.deck_load() if len(result.times) else None,
        "bed_weight": profile.bed_weight(),
        "partial": profile.partial,
        "strip": {
            "low": strip.low,
            "high": strip.high,
            "width": strip.width,
            "fill": profile.fill,
            "feed_end": "low" if strip.feed_end < 0 else "high",
            "feed_rate": strip.feed_rate,
            "deck_share": 1.0 / profile.scale,
            "sizes": list(strip.diameters),
            "fed": list(result.fed_by_type),
            "passed": list(result.passed_by_type),
            "discharged": list(result.discharged_by_type),
            "periods": {"planned": strip.periods, "run": len(result.period_velocities)},
            "steps_per_period": steps_each,
            "engine_wall_s": result.wall_s,
        },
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
        "mean_tilt": {"empty": coupled.mean_tilt(coupled.empty), "coupled": coupled.mean_tilt(coupled.coupled)},
    }


def _window(text):
    """``--window LO:HI`` as deck coordinates (LO, HI) [m], or None."""
    from pneuvib.exceptions import InputError

    if text is None:
        return None
    try:
        window = tuple(float(part) for part in text.split(":"))
        assert len(window) == 2 and all(math.isfinite(x) for x in window) and window[0] <= window[1]
    except (ValueError, AssertionError):
        raise InputError("--window", text, "LO:HI deck coordinates [m] with LO <= HI, e.g. -0.2:0.2") from None
    return window


def bed_options(args: argparse.Namespace, window) -> dict:
    """The options of :func:`~pneuvib.dem.dem_bed.dem_bed` the flags give, for the flags' geometry.

    Raises:
        InputError: A flag of the other geometry.
    """
    from pneuvib.exceptions import InputError

    cells_only, strip_only = {"--cell": args.cell}, {"--fill": args.fill, "--width": args.width}
    for flag, value in (strip_only if args.geometry == "cells" else cells_only).items():
        if value is not None:
            raise InputError(flag, value, f"no {flag} with --geometry {args.geometry}")
    options = dict(duration=args.duration, window=window, points=args.points, particles=args.particles)
    if args.geometry == "cells":
        options.update(cell=args.cell, particles=DEFAULT_PARTICLES if args.particles is None else args.particles)
        options["points"] = DEFAULT_POINTS if args.points is None else args.points
    else:
        options.update(fill=args.fill, width=args.width, frames=FRAMES if args.save else 0)
    return options


def run(args: argparse.Namespace) -> int:
    """Run the command; returns the exit code."""
    from pneuvib.dem.dem_bed import dem_bed
    from pneuvib.dem.liggghts_engine import LiggghtsEngine
    from pneuvib.exceptions import InputError
    from pneuvib.interruption import Interrupted
    from pneuvib.steady_state.methods import steady_state_of

    window = _window(args.window)
    machine = machine_with_feed(args)
    if args.geometry is None:
        args.geometry = "cells"
    options = bed_options(args, window)
    engine = LiggghtsEngine()  # the install hint, before any work, when it is missing
    start = clock.perf_counter()
    coupled = None
    if args.coupled:
        from pneuvib.dem.coupling import coupled_orbit

        if args.method != "periodic":
            raise InputError("--method", args.method, "periodic with --coupled: the bed's load is exchanged on the periodic orbit")
        coupled = coupled_orbit(machine, engine, geometry=args.geometry, progress=ProgressReport(), **options)
        profile, method, period = coupled.profile, "periodic", coupled.coupled.period
    else:
        steady = steady_state_of(machine, args.method)
        method, period = steady.method, steady.period
        profile = dem_bed(machine, period, engine, geometry=args.geometry, progress=ProgressReport(), **options)
    if args.geometry == "cells":
        data = dem_data(machine, profile, method, clock.perf_counter() - start)
    else:
        data = strip_data(machine, profile, period, method, clock.perf_counter() - start)
    data["coupled"] = None if coupled is None else coupled_data(coupled)
    if args.save:
        save(Path(args.save), data, profile, period, machine_label(args), args)
    if profile.partial:
        done, planned, unit = (
            (len(profile.cells), profile.planned, "deck cells")
            if args.geometry == "cells"
            else (len(profile.result.period_velocities), profile.strip.periods, "periods")
        )
        raise Interrupted(2, done, planned, unit, "what was finished is kept" + (f" in {args.save}, marked partial" if args.save else ""))
    if args.json:
        print(json.dumps(data))
        return 0
    print(summary(data, machine_label(args) + ("" if args.feed is None else f"; feed {args.feed}")))
    return 0


def save(folder: Path, data: dict, profile, period, label: str, args: argparse.Namespace) -> None:
    """``dem.json`` into ``folder`` and, for a strip with snapshots, ``machine.toml`` (the machine run,
    its overrides applied) and ``particles.npz``: the snapshot times [s], each particle's (id, type,
    s, w, n) in the deck's frame [m] a snapshot (padded with NaN), the types' diameters [m] and the
    platform's steady period (times, poses, ω), for ``pneuvib view --dem``; and ``deck_load.npz``, the
    bed's load on the whole deck over the run (:meth:`StripProfile.load_series`)."""
    from pneuvib.atomic_file import atomic_path
    from pneuvib.cli.machine_options import feed_and_set_overrides
    from pneuvib.machine.machine_file import save_machine

    folder.mkdir(parents=True, exist_ok=True)
    result = getattr(profile, "result", None)
    if result is not None and result.frames:
        save_machine(folder / "machine.toml", args.machine, feed_and_set_overrides(args), header=[f"the machine of pneuvib dem: {label}"])
        width = max(len(rows) for rows in result.frames)
        snapshots = np.full((len(result.frames), width, 5), np.nan)
        for k, rows in enumerate(result.frames):
            snapshots[k, : len(rows)] = rows
        with atomic_path(folder / "particles.npz", marked_partial=profile.partial) as temporary:
            with open(temporary, "wb") as stream:
                np.savez_compressed(
                    stream,
                    times=result.frame_times,
                    particles=snapshots,
                    diameters=np.asarray(profile.strip.diameters),
                    period_times=np.asarray(period.times),
                    period_poses=np.asarray(period.poses),
                    angular_frequency=np.float64(period.angular_frequency),
                    machine=np.str_(label),
                )
    if result is not None and len(result.times):  # the strip's load over time, on the whole deck
        force, moment = profile.load_series()
        with atomic_path(folder / "deck_load.npz", marked_partial=profile.partial) as temporary:
            with open(temporary, "wb") as stream:
                np.savez_compressed(stream, times=result.times, force=force, moment=moment)
    with atomic_path(folder / "dem.json", marked_partial=profile.partial) as temporary:
        temporary.write_text(json.dumps(data, indent=2))


def _along(velocity) -> float:
    """The along-deck component of a velocity: a number, or a spatial deck's (along, across)."""
    return velocity[0] if isinstance(velocity, list) else velocity


def summary(data: dict, label: str) -> str:
    """A readable table of the DEM profile."""
    m = data["material"]
    strip = data.get("strip")
    contacts = (
        f"d = {m['diameter'] * 1e3:g} mm, mu = {m['friction']:g}, e = {m['restitution']:g}, E = {m['youngs_modulus']:.3g} Pa, "
        f"rolling {m['rolling_friction']:g}; {data['method']} steady state"
    )
    if strip is None:
        lines = [
            f"pneuvib dem: {label}",
            f"engine {data['engine']}: {data['particles']} particles a cell, {data['duration']:.3g} s of machine time; {contacts}",
            "deck frame: t along the deck toward its +x end, w across it (a spatial deck's), n normal to it; each cell a "
            "periodic patch at its deck point on the deck's centre line",
        ]
    else:
        fill = (
            f"fed at its {strip['feed_end']} end at {strip['feed_rate'] * 1e3:.3g} g/s" if strip["fill"] == "feed" else "laid with a layer"
        )
        lines = [
            f"pneuvib dem: {label}",
            f"engine {data['engine']}: a strip over s = {strip['low'] * 1e3:+.1f} .. {strip['high'] * 1e3:+.1f} mm, "
            f"{strip['width'] * 1e3:.1f} mm wide ({strip['deck_share'] * 100:.1f} % of the deck's width), {fill}: "
            f"{data['particles']} particles in {data['duration']:.3g} s of machine time ({strip['engine_wall_s']:.1f} s); {contacts}",
            "in the deck's own frame (its translation and rotation as body forces); each bin over the run's second half",
        ]
    lines.append(f"{'s [mm]':>8} {'throw':>6} {'v DEM [mm/s]':>13} {'v particle [mm/s]':>18} {'bed [mm]':>9}  (v along the deck)")
    for p in data["profile"]:
        v = "-" if p["conveying_velocity"] is None else f"{_along(p['conveying_velocity']) * 1e3:.2f}"
        lines.append(
            f"{p['position'] * 1e3:8.1f} {p['throw_number']:6.2f} {v:>13} "
            f"{_along(p['particle_model_velocity']) * 1e3:18.2f} {p['bed_depth'] * 1e3:9.3f}"
        )
    if data["mean_conveying_velocity"] is not None:
        lines.append(f"mean conveying velocity {_along(data['mean_conveying_velocity']) * 1e3:.2f} mm/s along the deck")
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
                + ("" if p.get("kinetic_fraction") is None else f" (kinetic model {p['kinetic_fraction'] * 100:.1f} %)")
                for p in data["passage"]
                if p["fraction"] is not None
            )
            + f" in {data['duration']:.3g} s"
        )
    load = data["deck_load"]
    if load is not None and len(load["force"]["mean"]) == 3:  # a spatial deck: (t, w, n) and the moment's axes
        force, moment = load["force"], load["moment"]
        lines.append(
            "the bed's load on the deck (t, w, n): "
            + ", ".join(f"{m:+.4g} ± {a:.3g} N" for m, a in zip(force["mean"], force["amplitude"]))
            + f" (its weight {data['bed_weight']:.4g} N); moment about the CM (x, y, z): "
            + ", ".join(f"{m:+.3g} ± {a:.3g} N m" for m, a in zip(moment["mean"], moment["amplitude"]))
        )
    elif load is not None:
        force, moment = load["force"], load["moment"]
        lines.append(
            f"the bed's load on the deck: normal {force['mean'][1]:+.4g} N mean (its weight {data['bed_weight']:.4g} N) "
            f"± {force['amplitude'][1]:.3g} N at the drive frequency, tangential {force['mean'][0]:+.3g} ± {force['amplitude'][0]:.3g} N; "
            f"moment about y {moment['mean']:+.3g} ± {moment['amplitude']:.3g} N m"
        )
    return "\n".join(lines)
