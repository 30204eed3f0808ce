"""``pneuvib view``: watch the machine move in meshcat, live or as a saved page."""

from __future__ import annotations

import argparse
import math
import sys
import time
import webbrowser

from pneuvib.cli.machine_options import add_machine_options, machine_from_options
from pneuvib.cli.output_paths import output_path
from pneuvib.exceptions import InputError
from pneuvib.viewer.playback import (
    DEFAULT_MAGNIFICATION,
    MAX_SHOWN_DISPLACEMENT,
    MAX_SHOWN_TILT,
)

SOURCES = ("simulate", "kinematics", "optimum")


def add_parser(subparsers) -> None:
    """Register the command."""
    parser = subparsers.add_parser(
        "view",
        help="show the machine moving in meshcat (browser), live or saved as HTML",
        description="Play the machine's motion in meshcat: the steady state of a time simulation, "
        "the prescribed path of the inverse kinematics, or the steady state at the optimum of the "
        "paper's design problem (pneuvib optimize). Displacements are magnified about the "
        "centre of oscillation. The server listens on 127.0.0.1 only and stops on exit. World "
        "frame z up; the machine moves in the x-z plane.",
    )
    add_machine_options(parser)
    parser.add_argument("--from", dest="source", choices=SOURCES, default="simulate", help="what to play (default simulate)")
    parser.add_argument(
        "--magnify",
        type=float,
        help=f"displacement magnification (default {DEFAULT_MAGNIFICATION:g}); the legs stay drawn between their pivots "
        f"at any factor, and the tilt and the CM's displacement are capped, with a warning, where the picture would "
        f"stop being readable (±{math.degrees(MAX_SHOWN_TILT):g}°, {MAX_SHOWN_DISPLACEMENT * 100:.0f} %% of the pivot height)",
    )
    parser.add_argument(
        "--slow-motion",
        type=float,
        default=20.0,
        metavar="FACTOR",
        help="play FACTOR times slower than real time (default 20; 1 is real time)",
    )
    parser.add_argument(
        "--particles",
        type=int,
        metavar="N",
        help=f"particles riding on the deck, each on the particle model's own trajectory (default {DEFAULT_PARTICLES} on "
        "a planar machine; 0 for none; a spatial machine's are not drawn yet)",
    )
    parser.add_argument(
        "--dem",
        metavar="DIR",
        help="play a DEM run saved by pneuvib dem --geometry strip --save DIR (planar or spatial): its particles on the moving deck over the "
        "run's last periods, on the machine it ran (DIR/machine.toml); their heights above the deck magnified as the motion",
    )
    parser.add_argument(
        "--save", metavar="FILE.html", type=output_path(suffixes=(".html",)), help="write a self-contained animated page that opens offline"
    )
    parser.add_argument("--no-browser", action="store_true", help="do not open a browser; with --save, exit after saving")
    parser.set_defaults(run=run)


DEFAULT_PARTICLES = 9


def run(args: argparse.Namespace) -> int:
    """Run the command; returns the exit code."""
    from pneuvib.viewer.meshcat_viewer import MeshcatViewer

    if args.particles is not None and args.particles < 0:
        raise InputError("--particles", args.particles, "a count >= 0")
    if not args.slow_motion >= 1.0:
        raise InputError("--slow-motion", args.slow_motion, "a factor >= 1")
    if args.magnify is not None and not args.magnify > 0.0:
        raise InputError("--magnify", args.magnify, "a factor > 0")
    asked = args.magnify is not None
    args.magnify = DEFAULT_MAGNIFICATION if args.magnify is None else args.magnify
    if args.dem is not None:
        playback, machine_model = _dem_playback(args)
    else:
        playback, machine_model = _playback(args, machine_from_options(args))
    for note in playback.notes:  # a cap of the factor asked for is a warning; of the default, it is in the caption
        if asked:
            print(f"pneuvib: warning: {note}", file=sys.stderr)
    with MeshcatViewer(machine_model) as viewer:  # SIGTERM, latched as an interrupt by the command line, still stops the server
        viewer.show(playback, time_scale=1.0 / args.slow_motion)
        if args.save:
            viewer.save(args.save)
            print(f"saved {args.save} ({playback.caption(1.0 / args.slow_motion)})")
            if args.no_browser:
                return 0
        print(f"meshcat viewer: {viewer.url}")
        if not args.no_browser:
            webbrowser.open(viewer.url)
        print("serving until Ctrl-C")
        try:
            while True:
                time.sleep(0.5)
        except KeyboardInterrupt:
            print("stopped; meshcat server shut down")
    return 0


def _dem_playback(args):
    """(the DEM run saved in ``--dem DIR`` on its machine's steady motion, the model it plays on).

    Raises:
        InputError: ``--machine``, ``--set``, ``--from`` or ``--particles`` beside it, or a
            folder without a saved strip.
    """
    from pathlib import Path

    import numpy as np

    from pneuvib.ellipse.platform_period import PlatformPeriod
    from pneuvib.machine.machine_file import load_machine
    from pneuvib.model.mobility import machine_model_of
    from pneuvib.viewer.playback import Playback

    for flag, value, default in (("--machine", args.machine, None), ("--set", args.overrides, []), ("--from", args.source, "simulate")):
        if value != default:
            raise InputError(flag, value, "nothing with --dem: the run's own machine (DIR/machine.toml) is played")
    if args.particles is not None:
        raise InputError("--particles", args.particles, "nothing with --dem: the run's particles are played")
    folder = Path(args.dem)
    found = folder / "particles.npz"
    if not (found.is_file() and (folder / "machine.toml").is_file()):
        raise InputError(
            "--dem", args.dem, "a folder written by pneuvib dem --geometry strip --save DIR (particles.npz and machine.toml in it)"
        )
    machine = load_machine(folder / "machine.toml")
    with np.load(found) as saved:
        times, snapshots, diameters = saved["times"], saved["particles"], saved["diameters"]
        period = PlatformPeriod(saved["period_times"], saved["period_poses"], float(saved["angular_frequency"]))
    poses, label = period.at(times), f"DEM bed ({len(times)} snapshots)"
    model = machine_model_of(machine)
    playback = Playback.from_poses(model, times, poses, centre=period.mean_pose, magnification=args.magnify, label=label)
    return playback.with_dem_particles(machine, snapshots, diameters), model


def _playback(args, machine):
    """(what to play, the model it plays on) for ``--from``, on either mobility: the steady state
    (a planar machine's full chain, a spatial one's reduced coordinates), at the paper problem's
    optimum if asked, with the deck's particles; or the machine's [kinematics] path."""
    from pneuvib.cli.machine_options import check_layout
    from pneuvib.model.mobility import is_spatial, machine_model_of, moves_in_plane
    from pneuvib.simulation.time_simulation import SimulationSettings
    from pneuvib.steady_state.time_domain import simulate_machine
    from pneuvib.viewer.playback import Playback

    spatial = is_spatial(machine)
    if args.source == "kinematics":
        if machine.kinematics is None:
            raise InputError("--from", "kinematics", "simulate or optimum for this machine: it has no [kinematics] path to play")
        from pneuvib.kinematics import inverse_kinematics_of
        from pneuvib.kinematics.platform_motion import PlatformMotion

        model = machine_model_of(machine)
        path = PlatformMotion.paper_lissajous(machine, samples=64)  # (x, z, tilt) in the x-z plane
        result = inverse_kinematics_of(machine).solve(path.in_world() if spatial else path)
        return Playback.from_kinematics(model, result, magnification=args.magnify, label="section-5 path"), model
    check_layout(machine)
    label = "steady state" + (" (spatial)" if spatial else "")
    if args.source == "optimum":
        from pneuvib.machine.design_parameters import DesignParameters, with_design

        from pneuvib.optimisation.design_problem import DesignProblem

        optimum = DesignProblem(machine).solve_paper("xa").steady_state.parameters
        machine = with_design(machine, DesignParameters.from_vector(optimum))
        label = "optimum of the paper's problem (max xa)"
    model = machine_model_of(machine)
    steady = simulate_machine(machine, SimulationSettings(integrator="reduced") if spatial else None)
    playback = Playback.from_steady_state(model, steady, magnification=args.magnify, label=label)
    count = DEFAULT_PARTICLES if args.particles is None else args.particles
    if not moves_in_plane(machine):
        return playback.with_surface_particles(machine, steady.period, count), model
    return playback.with_particles(machine, steady.period, count), model
