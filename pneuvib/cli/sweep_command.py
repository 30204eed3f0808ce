"""``pneuvib sweep`` and ``pneuvib sweep-plot``: design sweeps on Dask, and heat maps of their results."""

from __future__ import annotations

import argparse
from pathlib import Path

from pneuvib.cli.machine_options import add_machine_options, machine_from_options
from pneuvib.cli.output_paths import FIGURE_FILE, output_path
from pneuvib.exceptions import InputError
from pneuvib.sweep.design_evaluation import OUTPUTS
from pneuvib.sweep.sweep_definition import METHODS


def add_parser(subparsers) -> None:
    """Register both commands."""
    parser = subparsers.add_parser(
        "sweep",
        help="evaluate a design grid or a Latin hypercube on dask.distributed, rows to Parquet",
        description="Evaluate the steady-state ellipse over a grid (or a Latin hypercube) of machine values "
        "on dask.distributed: a LocalCluster on 127.0.0.1 by default, or an existing cluster. Rows are "
        "written to a Parquet dataset folder as they finish, each keyed by its design (every override "
        "with its value, the method and its options), and the folder records the sweep's definition. "
        "Running the same command again resumes it; another grid or more samples over the same keys, "
        "machine and method add only the designs the folder lacks; anything else is refused (exit 2) "
        "and the folder is left as it is. Ctrl-C or SIGTERM keeps what is finished. Outputs are SI "
        "(alpha in degrees); world frame z up, x-z plane.",
    )
    add_machine_options(parser)
    parser.add_argument(
        "--grid",
        action="append",
        required=True,
        metavar="KEY=lo:hi:n",
        help="a swept machine value, e.g. supports.stiffness=7e4:1.3e5:9; repeatable",
    )
    parser.add_argument("--latin-hypercube", type=int, metavar="N", help="N Latin-hypercube samples over the grid ranges instead")
    parser.add_argument("--seed", type=int, default=0, help="seed of the Latin hypercube")
    parser.add_argument("--method", choices=METHODS, default="linear", help="how each design is evaluated (default linear)")
    parser.add_argument(
        "--out",
        default="results.parquet",
        metavar="DIR",
        type=output_path(folder=True),
        help="Parquet dataset folder, created with its parents if missing (default results.parquet)",
    )
    parser.add_argument("--scheduler", metavar="ADDRESS", help="address of an existing dask scheduler")
    parser.add_argument(
        "--workers", type=int, help="LocalCluster worker processes (default 2); not with --scheduler, whose cluster has its own workers"
    )
    parser.set_defaults(run=run_sweep_command)

    plot = subparsers.add_parser(
        "sweep-plot",
        help="heat map of a sweep output over two swept inputs",
        description="Heat map (a grid) or scatter (a Latin hypercube) of one output over two swept inputs. Any "
        "other swept input of a grid must be held at one of its values with --at KEY=VALUE; a hypercube's others "
        "are named in the title as not shown. Axes in SI units; world frame z up, x-z plane.",
    )
    plot.add_argument("results", metavar="DIR", help="the sweep's Parquet dataset")
    plot.add_argument("--x", required=True, metavar="KEY", help="swept key on the horizontal axis")
    plot.add_argument("--y", required=True, metavar="KEY", help="swept key on the vertical axis")
    plot.add_argument("--value", default="a", choices=OUTPUTS + ("wall_s",), help="output to colour (default a)")
    plot.add_argument(
        "--at",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="hold another swept input of a grid at one of its values (the nearest stored one); repeatable",
    )
    plot.add_argument("--out", default="sweep.png", metavar="FILE.png", type=FIGURE_FILE, help="image file (default sweep.png)")
    plot.set_defaults(run=run_plot_command)


def run_sweep_command(args: argparse.Namespace) -> int:
    """Run ``pneuvib sweep``."""
    from pneuvib.cli.progress_report import ProgressReport
    from pneuvib.sweep.design_points import GridAxis
    from pneuvib.sweep.result_store import ResultStore
    from pneuvib.sweep.sweep_definition import SweepDefinition
    from pneuvib.sweep.sweep_runner import run_sweep

    if args.scheduler is not None and args.workers is not None:
        raise InputError("--workers", args.workers, "no value with --scheduler: the scheduler's cluster has its own workers")
    machine = machine_from_options(args)
    axes = [GridAxis.parse(text, machine) for text in args.grid]
    definition = SweepDefinition(machine.to_dict(), tuple(axes), args.method, latin_hypercube=args.latin_hypercube, seed=args.seed)
    store = ResultStore(args.out)
    progress = ProgressReport()
    try:
        summary = run_sweep(
            definition, store, scheduler=args.scheduler, workers=2 if args.workers is None else args.workers, progress=progress
        )
    finally:
        progress.finish()
    workers = f"{summary.workers} worker{'s' if summary.workers != 1 else ''}"
    print(
        f"sweep: {summary.total} designs, {summary.skipped} already in {args.out}, {summary.evaluated} evaluated "
        f"({summary.failed} failed) by {workers} in {summary.wall_s:.1f} s ({args.method}); "
        f"the dataset holds {summary.stored} designs"
    )
    return 0


def run_plot_command(args: argparse.Namespace) -> int:
    """Run ``pneuvib sweep-plot``."""
    from pneuvib.machine.machine_file import parameter_unit
    from pneuvib.plotting.sweep_plot import plot_sweep
    from pneuvib.sweep.result_store import ResultStore

    if not Path(args.results).is_dir():
        raise InputError.unreadable(args.results, "no such folder: expected a sweep's Parquet dataset folder (pneuvib sweep --out)")
    store = ResultStore(args.results)
    table = store.read()
    manifest = store.manifest() or {}
    inputs = manifest.get("swept_keys") or [c for c in table.columns if "." in c]
    for key in (args.x, args.y):
        if key not in inputs:
            raise InputError(key, key, "a swept key: " + ", ".join(inputs))
    fixed = {}
    for text in args.at:
        key, sep, raw = text.partition("=")
        key = key.strip()
        if not sep or key not in inputs or key in (args.x, args.y):
            raise InputError(
                "--at", text, "KEY=VALUE with KEY another swept key: " + ", ".join(k for k in inputs if k not in (args.x, args.y))
            )
        try:
            wanted = float(raw)
        except ValueError:
            raise InputError("--at", text, "a number after KEY=") from None
        values = sorted(table[key].unique())
        fixed[key] = float(min(values, key=lambda v: abs(v - wanted)))
    others = [k for k in inputs if k not in (args.x, args.y) and k not in fixed and table[k].nunique() > 1]
    hypercube = any(run.get("kind") == "latin_hypercube" for run in manifest.get("runs", []))
    if others and not hypercube:
        choices = "; ".join(f"{k}: {', '.join(f'{v:.6g}' for v in sorted(table[k].unique()))}" for k in others)
        raise InputError(
            "--at",
            " ".join(args.at) or "(none)",
            f"a value for each other swept input ({choices}); the map shows one slice, it does not average",
        )
    for key, value in fixed.items():
        table = table[table[key] == value]
    units = {key: parameter_unit(key) for key in inputs}
    plot_sweep(table, args.x, args.y, args.value, args.out, units=units, fixed=fixed, unshown=others)
    where = f" at {', '.join(f'{k} = {v:.6g}' for k, v in fixed.items())}" if fixed else ""
    print(f"heat map of {args.value} over {args.x} and {args.y}{where} written to {args.out}")
    return 0
