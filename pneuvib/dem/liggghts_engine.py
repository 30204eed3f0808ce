"""The LIGGGHTS backend: a cell written as a LIGGGHTS input, run by its executable, its output read.

LIGGGHTS-PUBLIC 3.8 (Debian's ``liggghts`` package: ``apt-get install liggghts``). The cell is a
box periodic along (x) and across (y) the deck with the deck the plane z = 0 (a primitive
``wall/gran``, storing its force on each particle), Hertz contacts with tangential history and
the ``cdt`` rolling resistance, gravity in the deck frame (``fix gravity``) and minus the deck's
acceleration as a force m Aω² cos(ωt + φ) per axis on each particle (``fix addforce``, two
equal-style variables: as one gravity vector of variables each step took 6× the run), the
particles dropped from a simple-cubic lattice one layer thick. Every period the particles' mean
velocity along the deck is averaged by ``fix ave/time``, and the wall's total force on them over
each 64th of a period (every step's, so that no impact is missed between samples). The run's own log names the engine's last error.
"""

from __future__ import annotations

import math
import os
import shutil
import subprocess
import tempfile
import time as clock
from pathlib import Path
from typing import Optional

import numpy as np

from pneuvib.dem.dem_engine import CellResult, DemCell, DemEngine
from pneuvib.exceptions import BackendNotInstalledError, ComputationError

EXECUTABLE = "liggghts"
INSTALL_HINT = "apt-get install liggghts (Debian's LIGGGHTS-PUBLIC 3.8)"
FORCE_SAMPLES = 64  # wall-force samples per period


class DemEngineError(ComputationError):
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
        BackendNotInstalledError: It is not installed.
    """
    path = shutil.which(os.environ.get("PNEUVIB_LIGGGHTS", EXECUTABLE))
    if path is None:
        raise BackendNotInstalledError(EXECUTABLE, INSTALL_HINT)
    return path


def steps_of(cell: DemCell) -> tuple[int, float]:
    """(time steps a period, the step [s]): the cell's step rounded to a whole number of steps a
    period, at least ``FORCE_SAMPLES``."""
    period = 2.0 * math.pi / cell.harmonics.angular_frequency
    steps_per_period = max(int(round(period / cell.step)), FORCE_SAMPLES)
    return steps_per_period, period / steps_per_period


def cell_input(cell: DemCell) -> str:
    """The LIGGGHTS input of ``cell`` (SI units)."""
    h, m = cell.harmonics, cell.material
    omega = h.angular_frequency
    steps_per_period, step = steps_of(cell)
    sample = steps_per_period // FORCE_SAMPLES
    g_t, g_n = cell.gravity
    spacing = cell.lattice if cell.lattice > 0.0 else cell.side / max(int(round(math.sqrt(cell.particles))), 1)
    top = spacing * math.ceil(cell.particles / round(cell.side / spacing) ** 2)
    diameters = cell.diameters
    types = len(diameters)
    largest = max(diameters)
    bottom = -largest if not cell.aperture else -(10.0 * largest + cell.side)
    pairs = " ".join  # a types × types matrix of one value
    properties = (
        f"fix m1 all property/global youngsModulus peratomtype {' '.join([repr(m.youngs_modulus)] * types)}\n"
        f"fix m2 all property/global poissonsRatio peratomtype {' '.join([repr(m.poisson_ratio)] * types)}\n"
        f"fix m3 all property/global coefficientRestitution peratomtypepair {types} {pairs([repr(m.restitution)] * types**2)}\n"
        f"fix m4 all property/global coefficientFriction peratomtypepair {types} {pairs([repr(m.friction)] * types**2)}\n"
        f"fix m5 all property/global coefficientRollingFriction peratomtypepair {types} {pairs([repr(m.rolling_friction)] * types**2)}"
    )
    kinds = []  # the lattice's atoms, all of type 1, shared out among the types by their fractions
    fractions = list(cell.fractions) if cell.sizes else [1.0]
    for t in range(types, 1, -1):
        pool = sum(fractions[:t])
        kinds.append(f"set type 1 type/fraction {t} {min(fractions[t - 1] / pool, 1.0)!r} {7919 * t}")
    for t, diameter in enumerate(diameters, start=1):
        kinds.append(f"set type {t} diameter {diameter!r} density {m.density!r}")
        kinds.append(f"group kind{t} type {t}")
    kinds = "\n".join(kinds)
    if types == 1:  # every particle the same mass: one equal-style force, far cheaper than a per-atom one
        motion = (
            f"variable fx equal {m.mass * h.tangential_amplitude * omega**2!r}*cos(v_w*time+{h.tangential_phase!r})\n"
            f"variable fz equal {m.mass * h.normal_amplitude * omega**2!r}*cos(v_w*time+{h.normal_phase!r})"
        )
    else:
        motion = (
            f"variable fx atom mass*{h.tangential_amplitude * omega**2!r}*cos(v_w*time+{h.tangential_phase!r})\n"
            f"variable fz atom mass*{h.normal_amplitude * omega**2!r}*cos(v_w*time+{h.normal_phase!r})"
        )
    counts = " ".join(f"${{passed{t}}}" for t in range(1, types + 1))
    totals = " ".join(f"${{total{t}}}" for t in range(1, types + 1))
    tallies = "\n".join(
        f"variable passed{t} equal count(kind{t},below)\nvariable total{t} equal count(kind{t})" for t in range(1, types + 1)
    )
    if cell.aperture:  # the mesh's wires a fixed surface, a floor below it, the particles below it passed
        deck = (
            "fix deck all mesh/surface/stress file deck.stl type 1 stress on\n"
            "fix wall all wall/gran model hertz tangential history rolling_friction cdt mesh n_meshes 1 meshes deck\n"
            f"fix floor all wall/gran model hertz tangential history rolling_friction cdt primitive type 1 zplane {bottom + m.diameter!r}"
        )
        measures = (
            f"region above block INF INF INF INF {-m.diameter!r} INF units box\n"
            f"region below block INF INF INF INF INF {-m.diameter!r} units box\n"
            "variable px atom mass*vx\n"
            "compute momentum all reduce/region above sum v_px\n"
            "variable ma atom mass\n"
            "compute carried all reduce/region above sum v_ma\n"
            "variable vx equal c_momentum/(c_carried+1e-30)"
        )
        force = "f_deck[1] f_deck[3]"  # the particles' force on the mesh
    else:
        deck = "fix wall all wall/gran model hertz tangential history rolling_friction cdt primitive type 1 zplane 0.0 store_force yes"
        measures = (
            "variable vx equal vcm(all,x)\ncompute fw all reduce sum f_force_wall[1] f_force_wall[3]\n"
            f"region below block INF INF INF INF INF {bottom!r} units box"
        )
        force = "c_fw[1] c_fw[2]"  # the wall's force on the particles (the deck's is its opposite)
    return f"""# pneuvib DEM cell at s = {cell.position:+.6f} m
atom_style granular
atom_modify map array
boundary p p f
newton off
communicate single vel yes
units si
region box block 0 {cell.side!r} 0 {cell.side!r} {bottom!r} {top + cell.side + 20 * m.diameter!r} units box
create_box {types} box
neighbor {0.5 * m.diameter!r} bin
neigh_modify delay 0
{properties}
pair_style gran model hertz tangential history rolling_friction cdt
pair_coeff * *
timestep {step!r}
fix gravi all gravity {math.hypot(g_t, g_n)!r} vector {g_t!r} 0.0 {g_n!r}
variable w equal {omega!r}
{motion}
fix deck_motion all addforce v_fx 0.0 v_fz
{deck}
lattice sc {spacing!r} origin 0.5 0.5 0.5
region layer block 0 {cell.side!r} 0 {cell.side!r} 0.0 {top - 1e-12!r} units box
create_atoms 1 region layer
{kinds}
fix integr all nve/sphere
{measures}
{tallies}
fix velocities all ave/time 1 {steps_per_period} {steps_per_period} v_vx file velocities.txt
fix forces all ave/time 1 {sample} {sample} {force} file forces.txt
thermo_style custom step time atoms v_vx
thermo {steps_per_period}
thermo_modify lost ignore norm no
run {steps_per_period * cell.periods}
print "PASSED {counts}"
print "TOTAL {totals}"
"""  # noqa: E501 (one LIGGGHTS command a line)


def mesh_stl(side: float, aperture: float, wire: float) -> str:
    """An ASCII STL of a square mesh's wires over a cell of ``side`` (a whole number of pitches
    w + c) in the plane z = 0: strips along x of width c at each pitch, and between them strips
    along y, leaving w × w openings."""
    pitch = aperture + wire
    count = int(round(side / pitch))
    facets = []

    def rectangle(x0, y0, x1, y1):
        facets.extend([((x0, y0), (x1, y0), (x1, y1)), ((x0, y0), (x1, y1), (x0, y1))])

    for j in range(count):
        rectangle(0.0, j * pitch, side, j * pitch + wire)
        for i in range(count):
            rectangle(i * pitch, j * pitch + wire, i * pitch + wire, (j + 1) * pitch)
    lines = ["solid deck"]
    for facet in facets:
        lines += [
            "  facet normal 0 0 1",
            "    outer loop",
            *(f"      vertex {x!r} {y!r} 0.0" for x, y in facet),
            "    endloop",
            "  endfacet",
        ]
    return "\n".join(lines + ["endsolid deck", ""])


def _columns(path: Path, count: int) -> np.ndarray:
    """The numeric rows of a ``fix ave/time`` file, shape (n, count)."""
    rows = [line.split() for line in path.read_text(errors="replace").splitlines() if line.strip() and not line.startswith("#")]
    return np.array([[float(x) for x in row[:count]] for row in rows]).reshape(-1, count)


class LiggghtsEngine(DemEngine):
    """Runs cells with the ``liggghts`` executable, one process a cell, in a temporary folder.

    Raises:
        BackendNotInstalledError: LIGGGHTS is not installed (at construction).
    """

    name = "LIGGGHTS-PUBLIC 3.8"

    def __init__(self):
        self.executable = executable()

    def run(self, cell: DemCell, progress: Optional[callable] = None) -> CellResult:
        """Simulate ``cell``.

        Raises:
            DemEngineError: LIGGGHTS stopped with an error (its own last error line).
        """
        with tempfile.TemporaryDirectory(prefix="pneuvib-dem-") as folder:
            folder = Path(folder)
            (folder / "in.cell").write_text(cell_input(cell))
            if cell.aperture:
                (folder / "deck.stl").write_text(mesh_stl(cell.side, cell.aperture, cell.wire))
            start = clock.perf_counter()
            process = subprocess.Popen(
                [self.executable, "-in", "in.cell", "-log", "log.cell"],  # "-screen none" crashes the mesh reader (it prints to screen)
                cwd=folder,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.PIPE,
                text=True,
            )
            try:
                _, errors = process.communicate()
            except BaseException:  # an interrupt: the engine stops with the run
                process.kill()
                process.wait()
                raise
            wall = clock.perf_counter() - start
            log = (folder / "log.cell").read_text(errors="replace") if (folder / "log.cell").exists() else ""
            failed = [line for line in (log + "\n" + (errors or "")).splitlines() if line.startswith("ERROR")]
            if process.returncode != 0 or failed:
                raise DemEngineError(self.name, failed[-1] if failed else f"exit status {process.returncode}")
            velocities = _columns(folder / "velocities.txt", 2)
            forces = _columns(folder / "forces.txt", 3)
            passed = [[int(round(float(x))) for x in line.split()[1:]] for line in log.splitlines() if line.startswith("PASSED ")]
            totals = [[int(round(float(x))) for x in line.split()[1:]] for line in log.splitlines() if line.startswith("TOTAL ")]
        steps_per_period, step = steps_of(cell)
        return CellResult(
            cell=cell,
            period_velocities=velocities[:, 1],
            times=(forces[:, 0] - 0.5 * (steps_per_period // FORCE_SAMPLES)) * step,  # each interval's middle
            force=forces[:, 1:3] if cell.aperture else -forces[:, 1:3],  # on the mesh; or the wall's on them, reversed
            wall_s=wall,
            steps=steps_per_period * cell.periods,
            passed=sum(passed[-1]) if passed else 0,
            passed_by_type=tuple(passed[-1]) if passed else (),
            count_by_type=tuple(totals[-1]) if totals else (),
        )
