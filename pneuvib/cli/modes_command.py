"""``pneuvib modes``: natural frequencies, mode shapes and damping of the linearised machine."""

from __future__ import annotations

import argparse
import json
import math

import numpy as np

from pneuvib.cli.machine_options import add_machine_options, check_layout, machine_from_options, machine_label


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


SHAPE_NORMALISATION = "mass: shape^T M shape = 1, M the reduced mass over the platform's coordinates; largest entry positive"
FRAMES = {
    ("x", "z", "tilt"): ("pneuvib modes", "platform (x [m], z [m], tilt [rad]) in the world x-z plane, z up"),
    ("x", "y", "z", "rx", "ry", "rz"): (
        "pneuvib modes (spatial)",
        "the CM (x, y, z [m], world frame, z up) and the attitude's rotation vector (rx, ry, rz [rad])",
    ),
}  # by the platform's coordinates: the title and the coordinates' frame (another chart's: its own names)
UNITS = {"x": "m", "y": "m", "z": "m", "tilt": "rad", "rx": "rad", "ry": "rad", "rz": "rad"}


def run(args: argparse.Namespace) -> int:
    """Run the command; returns the exit code."""
    from pneuvib.linear.linear_model import LinearModel

    machine = machine_from_options(args)
    check_layout(machine)
    model = LinearModel(machine)
    coordinates = model.dynamics.chart.coordinates
    label, frame = FRAMES.get(
        tuple(coordinates),
        ("pneuvib modes (spatial)", "the platform's " + ", ".join(f"{c} [{UNITS[c]}]" for c in coordinates) + ", world frame, z up"),
    )
    modes = model.modes()
    data = {
        "modes": [
            {
                "frequency_hz": _finite(f),
                "damping_ratio": _finite(zeta),
                "unstable": bool(np.isnan(f)),
                "shape": dict(zip(coordinates, map(float, modes.shapes[:, i]))),
            }
            for i, (f, zeta) in enumerate(zip(modes.frequencies, modes.damping_ratios))
        ],
        "stable": modes.stable,
        "growing_modes": [
            {"growth_rate_per_s": mode.growth_rate, "oscillating": mode.oscillating, "damped_frequency_hz": mode.damped_frequency}
            for mode in modes.growing
        ],
        "shape_normalisation": SHAPE_NORMALISATION,
        "damping_ratio_definition": "modal estimate shape^T C shape / (2 omega) of the undamped shapes; see damped_modes",
        "damped_modes": [
            {
                "eigenvalue": {"real": mode.eigenvalue.real, "imag": mode.eigenvalue.imag},
                "oscillating": mode.oscillating,
                "natural_frequency_hz": mode.natural_frequency,
                "damped_frequency_hz": mode.damped_frequency,
                "damping_ratio": mode.damping_ratio,
                "decay_time_s": _finite(mode.decay_time),
                "growing": mode.growing,
            }
            for mode in modes.damped
        ],
        "overdamped": modes.overdamped,
        "frequencies_hz": [_finite(f) for f in modes.frequencies],
        "damping_ratios": [_finite(zeta) for zeta in modes.damping_ratios],
        "mode_shapes": {"coordinates": list(coordinates), "columns": modes.shapes.T.tolist(), "normalisation": SHAPE_NORMALISATION},
        "drive_frequency_hz": modes.drive_frequency,
        "regime": modes.regime,
        "equilibrium": dict(zip(coordinates, map(float, model.equilibrium))),
        **_matrices(model),
    }
    if args.json:
        print(json.dumps(data))
        return 0
    equilibrium = ", ".join(
        f"{name} = {value * (1e3 if UNITS[name] == 'm' else 1):.4f} {'mm' if UNITS[name] == 'm' else 'rad'}"
        for name, value in data["equilibrium"].items()
    )
    lines = [
        f"{label}: {machine_label(args)}",
        f"coordinates: {frame}",
        f"loaded equilibrium: {equilibrium}",
        "undamped modes (K phi = omega^2 M phi), shapes mass-normalised (phi^T M phi = 1), with the modal damping "
        "estimate phi^T C phi / (2 omega):",
    ]
    for i, (f, zeta) in enumerate(zip(modes.frequencies, modes.damping_ratios)):
        shape = ", ".join(f"{value:+.4f}" for value in modes.shapes[:, i])
        head = f"{f:7.3f} Hz, modal damping {zeta:.3f}" if math.isfinite(f) else "unstable (negative stiffness, omega^2 < 0)"
        lines.append(f"  mode {i + 1}: {head}, shape ({', '.join(coordinates)}) = ({shape})")
    lines.append("damped modes (state-space eigenvalues):")
    for mode in modes.damped:
        if mode.growing:
            kind = f"oscillating at {mode.damped_frequency:.3f} Hz and " if mode.oscillating else ""
            lines.append(f"  UNSTABLE: {kind}grows as exp({mode.growth_rate:+.1f} t), by e every {1e3 / mode.growth_rate:.2f} ms")
        elif mode.oscillating:
            lines.append(
                f"  oscillating: {mode.natural_frequency:7.3f} Hz natural, {mode.damped_frequency:7.3f} Hz damped, "
                f"damping ratio {mode.damping_ratio:.3f}"
            )
        else:
            lines.append(f"  overdamped: decays as exp({mode.growth_rate:.4g} t), time constant {mode.decay_time * 1e3:.4g} ms")
    if not modes.stable:
        lines.append(
            f"the equilibrium is UNSTABLE: {len(modes.growing)} mode(s) grow, so the machine has no steady state about it "
            "(simulate refuses it); stiffen the supports or change the layout"
        )
    elif modes.overdamped:
        lines.append("every damped mode is overdamped: the free machine does not oscillate")
    lines.append(
        f"drive {modes.drive_frequency:.2f} Hz: "
        + (
            "no resonance regime about an unstable equilibrium"
            if modes.regime == "unstable"
            else f"{modes.regime} (against the undamped frequencies)"
        )
    )
    print("\n".join(lines))
    return 0


def _finite(value: float):
    """A float for the JSON, None where it is not finite (JSON has no NaN or infinity)."""
    return float(value) if math.isfinite(value) else None


def _matrices(model) -> dict:
    """The reduced mass, stiffness and damping matrices of a linear model, for the JSON."""
    return {"mass_matrix": model.mass.tolist(), "stiffness_matrix": model.stiffness.tolist(), "damping_matrix": model.damping.tolist()}
