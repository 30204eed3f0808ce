"""The LIGGGHTS backend: a cell or a strip written as a LIGGGHTS input, run by its executable, its output read.

LIGGGHTS-PUBLIC 3.8 (Debian's ``liggghts`` package: ``apt-get install liggghts``), one process a
run in a temporary folder; :mod:`liggghts_cell` and :mod:`liggghts_strip` write the inputs. The
run's progress is read from its log as it goes, and its own log names the engine's last error.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
import time as clock
import warnings
from pathlib import Path
from typing import Optional

import numpy as np

from pneuvib.dem.deck_meshes import stl, wire_mesh
from pneuvib.dem.dem_engine import CellResult, DemCell, DemEngine, DemStrip, StripResult
from pneuvib.dem.liggghts_cell import FORCE_SAMPLES, cell_input, steps_of
from pneuvib.dem.liggghts_strip import strip_files, strip_steps
from pneuvib.exceptions import ComputationError, InputError

EXECUTABLE = "liggghts"
INSTALL_HINT = "apt-get install liggghts (Debian's LIGGGHTS-PUBLIC 3.8)"
# its output unbuffered, so that an error line reaches the screen file before MPI aborts the run
UNBUFFERED = ("stdbuf", "-o0", "-e0") if shutil.which("stdbuf") else ()


class ComputationError(ComputationError):
    """The DEM engine failed.

    Attributes:
        engine: The engine's name.
        line: Its own last error line.
    """

    def __init__(self, engine: str, line: str):
        self.engine, self.line = engine, line
        super().__init__(f"{engine} failed: {line}")


def executable() -> str:
    """The LIGGGHTS executable's path.

    Raises:
        InputError: It is not installed.
    """
    path = shutil.which(os.environ.get("PNEUVIB_LIGGGHTS", EXECUTABLE))
    if path is None:
        raise InputError.not_installed(EXECUTABLE, INSTALL_HINT)
    return path


def _columns(path: Path, count: int) -> np.ndarray:
    """The numeric rows of a ``fix ave/time`` file, shape (n, count)."""
    rows = [line.split() for line in path.read_text(errors="replace").splitlines() if line.strip() and not line.startswith("#")]
    return np.array([[float(x) for x in row[:count]] for row in rows]).reshape(-1, count)


def _dump_blocks(path: Path) -> list[tuple[int, np.ndarray]]:
    """The snapshots of a ``dump custom`` file: (time step, rows (m, columns)) each."""
    if not path.exists():
        return []
    blocks, lines = [], path.read_text(errors="replace").splitlines()
    i = 0
    while i < len(lines):
        if lines[i].startswith("ITEM: TIMESTEP"):
            step, count = int(lines[i + 1]), int(lines[i + 3])
            start = i + 9  # TIMESTEP, its value, NUMBER OF ATOMS, its value, BOX BOUNDS and 3 lines, ATOMS
            rows = [row.split() for row in lines[start : start + count]]
            if len(rows) < count:  # cut off by an interrupt
                break
            blocks.append((step, np.array(rows, dtype=float).reshape(count, -1) if count else np.zeros((0, 5))))
            i = start + count
        else:
            i += 1
    return blocks


def _crossings(path: Path) -> np.ndarray:
    """The diameters [m] of the particles a ``fix massflow/mesh`` file lists (its rows: id, diameter, …)."""
    if not path.exists():
        return np.zeros(0)
    rows = [line.split() for line in path.read_text(errors="replace").splitlines() if line.strip() and not line.startswith("#")]
    return np.array([float(row[1]) for row in rows if len(row) >= 2])


def _profile_blocks(path: Path) -> list[np.ndarray]:
    """The blocks of a ``fix ave/spatial`` file, each (bins, 5): bin, coordinate, count, vx, mass density."""
    if not path.exists():
        return []
    lines = [line for line in path.read_text(errors="replace").splitlines() if line.strip() and not line.startswith("#")]
    blocks, i = [], 0
    while i < len(lines):
        bins = int(lines[i].split()[1])
        rows = lines[i + 1 : i + 1 + bins]
        if len(rows) < bins:
            break
        blocks.append(np.array([row.split() for row in rows], dtype=float))
        i += 1 + bins
    return blocks


def _by_type(diameters: np.ndarray, types: tuple) -> tuple:
    """How many of ``diameters`` fall to each of the particle ``types``' diameters (the nearest)."""
    if not len(diameters):
        return tuple(0 for _ in types)
    nearest = np.argmin(np.abs(np.asarray(diameters)[:, None] - np.asarray(types)[None, :]), axis=1)
    return tuple(int(np.sum(nearest == t)) for t in range(len(types)))


class LiggghtsEngine(DemEngine):
    """Runs cells and strips with the ``liggghts`` executable, one process a run, in a temporary folder.

    Raises:
        InputError: LIGGGHTS is not installed (at construction).
    """

    name = "LIGGGHTS-PUBLIC 3.8"

    def __init__(self):
        self.executable = executable()

    def _execute(self, folder: Path, files: dict, total_steps: int, progress=None) -> tuple[float, str, bool]:
        """Run the input ``in.run`` of ``files`` in ``folder``; (wall time [s], its log, interrupted).
        ``progress(fraction)`` is told the share of ``total_steps`` done, from the log's thermo lines.
        An interrupt stops the engine and returns what it wrote, marked interrupted.

        Raises:
            ComputationError: LIGGGHTS stopped with an error (its own last error line).
        """
        for name, text in files.items():
            (folder / name).write_text(text)
        start = clock.perf_counter()
        log_path = folder / "log.run"
        with open(folder / "screen.txt", "w") as screen:
            process = subprocess.Popen(  # "-screen none" crashes the mesh reader (it prints to screen)
                [*UNBUFFERED, self.executable, "-in", "in.run", "-log", "log.run"], cwd=folder, stdout=screen, stderr=subprocess.STDOUT
            )
            interrupted, done = False, 0
            try:
                while process.poll() is None:
                    try:
                        process.wait(timeout=0.5)
                    except subprocess.TimeoutExpired:
                        pass
                    if progress is not None and log_path.exists():
                        steps = [
                            int(line.split()[0]) for line in log_path.read_text(errors="replace").splitlines()[-40:] if _is_thermo(line)
                        ]
                        if steps and steps[-1] > done:
                            done = steps[-1]
                            progress(min(done / total_steps, 1.0))
            except KeyboardInterrupt:  # Ctrl-C, or the latched signal of the command line: the engine stops with the run
                interrupted = True
                process.kill()
                process.wait()
        wall = clock.perf_counter() - start
        log = log_path.read_text(errors="replace") if log_path.exists() else ""
        screen = (folder / "screen.txt").read_text(errors="replace")
        failed = [line.strip() for line in (log + "\n" + screen).splitlines() if line.strip().startswith("ERROR")]
        if not interrupted and (process.returncode != 0 or failed):
            if failed:
                raise ComputationError.engine(self.name, failed[-1])
            kept = Path(tempfile.mkdtemp(prefix="pneuvib-dem-failed-"))  # no error line: keep the run to look into
            shutil.copytree(folder, kept, dirs_exist_ok=True)
            steps = [line.split()[0] for line in log.splitlines() if _is_thermo(line)]
            how = f"killed by signal {-process.returncode}" if process.returncode < 0 else f"exit status {process.returncode}"
            raise ComputationError.engine(
                self.name, f"{how} after step {steps[-1] if steps else 0}, no error line; its input and output are kept in {kept}"
            )
        return wall, log, interrupted

    def run(self, cell: DemCell, progress: Optional[callable] = None) -> CellResult:
        """Simulate ``cell``.

        Raises:
            ComputationError: LIGGGHTS stopped with an error (its own last error line).
            KeyboardInterrupt: Interrupted (a cell is kept whole or not at all).
        """
        steps_per_period, step = steps_of(cell)
        files = {"in.run": cell_input(cell)}
        if cell.aperture:
            files["deck.stl"] = stl(wire_mesh(0.0, cell.side, 0.0, cell.side, cell.aperture, cell.wire))
        with tempfile.TemporaryDirectory(prefix="pneuvib-dem-") as folder:
            folder = Path(folder)
            wall, log, interrupted = self._execute(folder, files, steps_per_period * cell.periods, progress)
            if interrupted:
                raise KeyboardInterrupt
            axes = 3 if cell.across else 2  # (t, w, n) or (t, n)
            velocities = _columns(folder / "velocities.txt", axes)
            forces = _columns(folder / "forces.txt", axes + 1)
            passed = [[int(round(float(x))) for x in line.split()[1:]] for line in log.splitlines() if line.startswith("PASSED ")]
            totals = [[int(round(float(x))) for x in line.split()[1:]] for line in log.splitlines() if line.startswith("TOTAL ")]
        return CellResult(
            cell=cell,
            period_velocities=velocities[:, 1:] if cell.across else velocities[:, 1],
            times=(forces[:, 0] - 0.5 * (steps_per_period // FORCE_SAMPLES)) * step,  # each interval's middle
            force=forces[:, 1:] if cell.aperture else -forces[:, 1:],  # on the mesh; or the wall's on them, reversed
            wall_s=wall,
            steps=steps_per_period * cell.periods,
            passed=sum(passed[-1]) if passed else 0,
            passed_by_type=tuple(passed[-1]) if passed else (),
            count_by_type=tuple(totals[-1]) if totals else (),
        )

    def run_strip(self, strip: DemStrip, progress: Optional[callable] = None) -> StripResult:
        """Simulate ``strip``. Interrupted, it returns the whole periods the engine finished, marked partial.

        Raises:
            ComputationError: LIGGGHTS stopped with an error (its own last error line).

        Warns:
            UserWarning: The engine fed fewer particles than asked (its feed zone too small for the rate).
        """
        steps, step = strip_steps(strip)
        files, layout = strip_files(strip)
        files["in.run"] = files.pop("in.strip")
        with tempfile.TemporaryDirectory(prefix="pneuvib-dem-") as folder:
            folder = Path(folder)
            wall, log, interrupted = self._execute(folder, files, steps * strip.periods, progress)
            blocks = _profile_blocks(folder / "profile.txt")
            forces = _columns(folder / "forces.txt", 7)
            census = _dump_blocks(folder / "census.txt")
            frames = _dump_blocks(folder / "frames.txt")
            passed, overs, spilt = (_crossings(folder / name) for name in ("passed.txt", "overs.txt", "spill.txt"))
        if "Less insertions than requested" in log:
            warnings.warn(
                f"{self.name} fed fewer particles than asked: the feed zone could not hold a feed of {strip.feed_rate:g} kg/s "
                "at once; the bed is thinner than the feed rate's",
                stacklevel=2,
            )
        periods = len(blocks)
        bin_width = (strip.high - strip.low) / strip.bins
        centres = strip.low + bin_width * (np.arange(strip.bins) + 0.5)
        velocities, masses = np.full((periods, strip.bins), np.nan), np.zeros((periods, strip.bins))
        for k, block in enumerate(blocks):
            for row in block:
                index = int(np.argmin(np.abs(centres - row[1])))
                if abs(centres[index] - row[1]) < 0.25 * bin_width:  # a bin over the deck (not past its ends)
                    masses[k, index] = row[4] * bin_width * strip.width * layout.height
                    velocities[k, index] = row[3] if row[2] > 0.0 else np.nan
        diameters = strip.diameters
        present = _by_type(np.zeros(0), diameters)
        if census:
            rows = census[-1][1]
            on_deck = rows[rows[:, 2] > layout.catch] if len(rows) else rows  # not those falling out below the planes
            kinds = on_deck[:, 1].astype(int) if len(on_deck) else np.zeros(0, dtype=int)
            present = tuple(int(np.sum(kinds == t)) for t in range(1, len(diameters) + 1))
        passed_by, overs_by = _by_type(passed, diameters), _by_type(np.r_[overs, spilt], diameters)
        fed = tuple(p + q + r for p, q, r in zip(present, passed_by, overs_by))
        kept = forces[forces[:, 0] <= periods * steps + 0.5] if periods else forces[:0]
        times = (kept[:, 0] - 0.5 * (steps // FORCE_SAMPLES)) * step
        _, turn = strip.motion_at(times)  # the deck frame's force and moment in the strip's frame
        return StripResult(
            strip=strip,
            edges=strip.low + bin_width * np.arange(strip.bins + 1),
            period_velocities=velocities,
            period_masses=masses,
            times=times,
            force=np.einsum("nij,nj->ni", turn, kept[:, 1:4]),
            torque=np.einsum("nij,nj->ni", turn, kept[:, 4:7]),
            wall_s=wall,
            steps=periods * steps,
            fed_by_type=fed,
            passed_by_type=passed_by,
            discharged_by_type=overs_by,
            frame_times=np.array([s * step for s, _ in frames]),
            frames=[rows[:, :5] for _, rows in frames],
            partial=interrupted,
        )


def _is_thermo(line: str) -> bool:
    """A thermo line of the log: the step, the time and the atoms, numbers."""
    parts = line.split()
    return (
        len(parts) == 3
        and parts[0].isdigit()
        and all(p.replace(".", "", 1).replace("e-", "").replace("e+", "").isdigit() for p in parts[1:])
    )
