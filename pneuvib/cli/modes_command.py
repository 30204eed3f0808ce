"""``pneuvib modes``: natural frequencies, mode shapes and damping of the linearised machine."""

from __future__ import annotations

import argparse
import json

from pneuvib.cli.machine_options import add_machine_options, machine_from_options, machine_label


def add_parser(subparsers) -> None:
    """Register the command."""
    parser = subparsers.add_parser(
        "modes",
        help="natural frequencies, mode shapes and damping ratios about the loaded equilibrium",
        description="Linearise the closed-chain dynamics about the static equilibrium under gravity and the "
        "mean actuator force, in the platform's coordinates (x, z, tilt): world frame, z up, motion in "
        "the x-z plane. Says whether the drive runs pre- or post-resonant.",
    )
    add_machine_options(parser)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Run the command; returns the exit code."""
    from pneuvib.linear.linear_model import LinearModel

    model = LinearModel(machine_from_options(args))
    modes = model.modes()
    data = {
        "frequencies_hz": modes.frequencies.tolist(),
        "damping_ratios": modes.damping_ratios.tolist(),
        "mode_shapes": {"coordinates": ["x", "z", "tilt"], "columns": modes.shapes.tolist()},
        "drive_frequency_hz": modes.drive_frequency,
        "regime": modes.regime,
        "equilibrium": {"x": model.equilibrium[0], "z": model.equilibrium[1], "tilt": model.equilibrium[2]},
        "mass_matrix": model.mass.tolist(),
        "stiffness_matrix": model.stiffness.tolist(),
        "damping_matrix": model.damping.tolist(),
    }
    if args.json:
        print(json.dumps(data))
        return 0
    lines = [
        f"pneuvib modes: {machine_label(args)}",
        "coordinates: platform (x [m], z [m], tilt [rad]) in the world x-z plane, z up",
        f"loaded equilibrium: x = {model.equilibrium[0] * 1e3:.4f} mm, z = {model.equilibrium[1] * 1e3:.4f} mm, "
        f"tilt = {model.equilibrium[2]:.2e} rad",
    ]
    for i, (f, zeta) in enumerate(zip(modes.frequencies, modes.damping_ratios)):
        shape = modes.shapes[:, i] / abs(modes.shapes[:, i]).max()
        lines.append(f"mode {i + 1}: {f:7.3f} Hz, damping ratio {zeta:.3f}, shape (x, z, tilt) = "
                     f"({shape[0]:+.3f}, {shape[1]:+.3f}, {shape[2]:+.3f})")
    lines.append(f"drive {modes.drive_frequency:.2f} Hz: {modes.regime}")
    print("\n".join(lines))
    return 0
