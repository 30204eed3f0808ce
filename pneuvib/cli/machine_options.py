"""Command-line options shared by the commands that act on a machine."""

from __future__ import annotations

import argparse

from pneuvib.exceptions import InputError
from pneuvib.machine.machine_file import load_machine, reference_machine_path
from pneuvib.machine.parameters import Machine


def add_machine_options(parser: argparse.ArgumentParser) -> None:
    """Add ``--machine FILE`` and ``--set KEY=VALUE``."""
    parser.add_argument(
        "--machine",
        metavar="FILE",
        help="machine TOML file, or a shipped machine by name: reference (the default, the paper's planar machine), "
        "hexapod (a spatial reference machine) or planar-twin (the reference machine written as a spatial one, its "
        "platform held in the x-z plane)",
    )
    parser.add_argument(
        "--set",
        metavar="KEY=VALUE",
        action="append",
        default=[],
        dest="overrides",
        help="override a machine value by dotted key, e.g. supports.stiffness=7e4 or legs.leg1.bore=0.03; repeatable",
    )


def machine_from_options(args: argparse.Namespace) -> Machine:
    """The machine the options name (planar or spatial), with the overrides applied."""
    return load_machine(args.machine, args.overrides)


def add_feed_option(parser: argparse.ArgumentParser) -> None:
    """Add ``--feed FILE``: a feed file's [feed] and [screen] set on the machine before ``--set``."""
    parser.add_argument(
        "--feed",
        metavar="FILE",
        help="a TOML file of [feed] (and optionally [screen]) tables set on the machine, or a shipped feed by name: gravel "
        "(0-10 mm gravel at 0.1 kg/s on a 5 mm mesh); --set values apply after it",
    )


def machine_with_feed(args: argparse.Namespace) -> Machine:
    """The machine the options name with ``--feed``'s tables set first, then ``--set``'s."""
    options = argparse.Namespace(**vars(args))
    options.overrides = feed_and_set_overrides(args)
    return machine_from_options(options)


def feed_and_set_overrides(args: argparse.Namespace) -> list[str]:
    """The overrides ``KEY=VALUE`` of ``--feed``'s tables, then of ``--set``."""
    import json

    from pneuvib.machine.machine_file import feed_overrides

    if getattr(args, "feed", None) is None:
        return list(args.overrides)
    return [f"{key}={json.dumps(value)}" for key, value in feed_overrides(args.feed).items()] + list(args.overrides)


def check_layout(machine) -> None:
    """Refuse a layout whose legs' springs leave a direction of the platform free (a singular
    stiffness: the dynamics have nothing to hold it), naming that direction in the platform's
    coordinates (:meth:`~pneuvib.dynamics.reduced_machine_dynamics.ReducedMachineDynamics.soft_direction`).

    Raises:
        InputError: Such a layout.
    """
    from pneuvib.dynamics.reduced_machine_dynamics import ReducedMachineDynamics
    from pneuvib.machine.design_parameters import nominal_vector

    dynamics = ReducedMachineDynamics.of(machine)
    direction = dynamics.soft_direction(nominal_vector(machine))
    if direction is not None:
        names = dynamics.chart.coordinates
        named = ", ".join(f"{name} {value:+.3f}" for name, value in zip(names, direction) if abs(value) > 1e-3)
        raise InputError(
            "legs",
            f"a layout that leaves the direction ({named}) free",
            f"pivots whose legs' springs hold every direction of the platform ({', '.join(names)}); this one has no "
            "stiffness at the reference pose (pneuvib.optimisation.spatial_layout_search finds spatial layouts that hold)",
        )


def machine_label(args: argparse.Namespace) -> str:
    """Where the machine came from, for summaries."""
    source = args.machine or f"reference machine ({reference_machine_path().name})"
    return source + (f" with {', '.join(args.overrides)}" if args.overrides else "")
