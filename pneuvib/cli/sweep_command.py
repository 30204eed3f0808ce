"""``pneuvib sweep`` and ``pneuvib sweep-plot``: design sweeps on Dask, and heat maps of their results."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from pneuvib.cli.machine_options import add_machine_options, machine_from_options
from pneuvib.exceptions import InvalidParameterError, OutputError
from pneuvib.sweep.design_evaluation import METHODS, OUTPUTS


def add_parser(subparsers) -> None:
    """Register both commands."""
    parser = subparsers.add_parser(
        "sweep",
        help="evaluate a design grid or a Latin hypercube on dask.distributed, rows to Parquet",
        description="Evaluate the steady-state ellipse over a grid (or a Latin hypercube) of machine values "
        "on dask.distributed: a LocalCluster on 127.0.0.1 by default, or an existing cluster. Rows are "
        "written to a Parquet dataset as they finish; running the same command again resumes, with no "
        "row lost or repeated. Outputs are SI (alpha in degrees); world frame z up, x-z plane.",
    )
    add_machine_options(parser)
    parser.add_argument("--grid", action="append", required=True, metavar="KEY=lo:hi:n",
                        help="a swept machine value, e.g. supports.stiffness=7e4:1.3e5:9; repeatable")
    parser.add_argument("--latin-hypercube", type=int, metavar="N", help="N Latin-hypercube samples over the grid ranges instead")
    parser.add_argument("--seed", type=int, default=0, help="seed of the Latin hypercube")
    parser.add_argument("--method", choices=METHODS, default="linear", help="how each design is evaluated (default linear)")
    parser.add_argument("--out", default="results.parquet", metavar="DIR", help="Parquet dataset folder (default results.parquet)")
    parser.add_argument("--scheduler", metavar="ADDRESS", help="address of an existing dask scheduler")
    parser.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes (default 2)")
    parser.set_defaults(run=run_sweep_command)

    plot = subparsers.add_parser("sweep-plot", help="heat map of a sweep output over two swept inputs")
    plot.add_argument("results", metavar="DIR", help="the sweep's Parquet dataset")
    plot.add_argument("--x", required=True, metavar="KEY", help="swept key on the horizontal axis")
    plot.add_argument("--y", required=True, metavar="KEY", help="swept key on the vertical axis")
    plot.add_argument("--value", default="a", choices=OUTPUTS + ("wall_s",), help="output to colour (default a)")
    plot.add_argument("--out", default="sweep.png", metavar="FILE.png", help="image file (default sweep.png)")
    plot.set_defaults(run=run_plot_command)


def run_sweep_command(args: argparse.Namespace) -> int:
    """Run ``pneuvib sweep``."""
    from pneuvib.sweep.design_points import GridAxis, design_points
    from pneuvib.sweep.result_store import ResultStore
    from pneuvib.sweep.sweep_runner import run_sweep

    machine = machine_from_options(args)
    axes = [GridAxis.parse(text, machine) for text in args.grid]
    points = design_points(axes, args.latin_hypercube, args.seed)
    store = ResultStore(args.out)
    summary = run_sweep(machine, points, store, method=args.method, scheduler=args.scheduler, workers=args.workers,
                        progress=_progress_bar)
    print(file=sys.stderr)
    print(f"sweep: {summary.total} designs, {summary.skipped} already in {args.out}, {summary.evaluated} evaluated "
          f"({summary.failed} failed) by {summary.workers} workers in {summary.wall_s:.1f} s ({args.method})")
    return 0


def _progress_bar(done: int, total: int) -> None:
    width = 40
    filled = int(width * done / max(total, 1))
    print(f"\r[{'#' * filled}{'.' * (width - filled)}] {done}/{total}", end="", file=sys.stderr, flush=True)


def run_plot_command(args: argparse.Namespace) -> int:
    """Run ``pneuvib sweep-plot``."""
    from pneuvib.plotting.sweep_plot import plot_sweep
    from pneuvib.sweep.result_store import ResultStore

    if not Path(args.results).is_dir():
        raise OutputError(args.results, "is not a sweep's Parquet dataset folder")
    table = ResultStore(args.results).read()
    for key in (args.x, args.y):
        if key not in table.columns:
            inputs = [c for c in table.columns if "." in c]
            raise InvalidParameterError(key, key, "a swept key: " + ", ".join(inputs))
    plot_sweep(table, args.x, args.y, args.value, args.out)
    print(f"heat map of {args.value} over {args.x} and {args.y} written to {args.out}")
    return 0
