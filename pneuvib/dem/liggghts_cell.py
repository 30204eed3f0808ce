"""A deck point's periodic cell as a LIGGGHTS input.

The cell is a box periodic along (x) and across (y) the deck with the deck the plane z = 0 (a primitive
``wall/gran``, storing its force on each particle), Hertz contacts with tangential history and
the ``cdt`` rolling resistance, gravity in the deck frame (``fix gravity``) and minus the deck's
acceleration as a force m Aω² cos(ωt + φ) per axis on each particle (``fix addforce``, one
equal-style variable an axis: as one gravity vector of variables each step took 6× the run), the
particles dropped from a simple-cubic lattice one layer thick. Every period the particles' mean
velocity along the deck is averaged by ``fix ave/time``, and the wall's total force on them over
each 64th of a period (every step's, so that no impact is missed between samples). A spatial
deck's point moves across the deck too: its cell is pushed along y as well, and reports the
velocity and the force across it beside the others.
"""

from __future__ import annotations

import math

from pneuvib.dem.dem_engine import DemCell

FORCE_SAMPLES = 64  # wall-force samples per period


def steps_per_period(period: float, step: float) -> tuple[int, float]:
    """(time steps a period, the step [s]): ``step`` shortened to a whole multiple of
    ``FORCE_SAMPLES`` steps a period."""
    count = FORCE_SAMPLES * max(int(math.ceil(period / step / FORCE_SAMPLES)), 1)
    return count, period / count


def properties(material, types: int) -> str:
    """The contact properties, one value for every type and pair of types."""

    def pairs(value):
        return " ".join([repr(value)] * types**2)

    return (
        f"fix m1 all property/global youngsModulus peratomtype {' '.join([repr(material.youngs_modulus)] * types)}\n"
        f"fix m2 all property/global poissonsRatio peratomtype {' '.join([repr(material.poisson_ratio)] * types)}\n"
        f"fix m3 all property/global coefficientRestitution peratomtypepair {types} {pairs(material.restitution)}\n"
        f"fix m4 all property/global coefficientFriction peratomtypepair {types} {pairs(material.friction)}\n"
        f"fix m5 all property/global coefficientRollingFriction peratomtypepair {types} {pairs(material.rolling_friction)}"
    )


def steps_of(cell: DemCell) -> tuple[int, float]:
    """(time steps a period, the step [s]) of ``cell`` (:func:`steps_per_period`)."""
    return steps_per_period(2.0 * math.pi / cell.harmonics.angular_frequency, cell.step)


def cell_input(cell: DemCell) -> str:
    """The LIGGGHTS input of ``cell`` (SI units)."""
    h, m = cell.harmonics, cell.material  # the deck frame's x along the deck, y across it, z normal to it
    omega = h.angular_frequency
    steps_per_period, step = steps_of(cell)
    sample = steps_per_period // FORCE_SAMPLES
    g_t, g_w, g_n = cell.gravity
    (a_t, p_t), (a_w, p_w), (a_n, p_n) = cell.axes
    spacing = cell.lattice if cell.lattice > 0.0 else cell.side / max(int(round(math.sqrt(cell.particles))), 1)
    top = spacing * math.ceil(cell.particles / round(cell.side / spacing) ** 2)
    diameters = cell.diameters
    types = len(diameters)
    largest = max(diameters)
    bottom = -largest if not cell.aperture else -(10.0 * largest + cell.side)
    kinds = []  # the lattice's atoms, all of type 1, shared out among the types by their fractions
    fractions = list(cell.fractions) if cell.sizes else [1.0]
    for t in range(types, 1, -1):
        pool = sum(fractions[:t])
        kinds.append(f"set type 1 type/fraction {t} {min(fractions[t - 1] / pool, 1.0)!r} {7919 * t}")
    for t, diameter in enumerate(diameters, start=1):
        kinds.append(f"set type {t} diameter {diameter!r} density {m.density!r}")
        kinds.append(f"group kind{t} type {t}")
    kinds = "\n".join(kinds)
    axes = (("x", a_t, p_t), ("y", a_w, p_w), ("z", a_n, p_n)) if cell.across else (("x", a_t, p_t), ("z", a_n, p_n))
    if types == 1:  # every particle the same mass: one equal-style force, far cheaper than a per-atom one
        motion = "\n".join(f"variable f{axis} equal {m.mass * a * omega**2!r}*cos(v_w*time+{phase!r})" for axis, a, phase in axes)
    else:
        motion = "\n".join(f"variable f{axis} atom mass*{a * omega**2!r}*cos(v_w*time+{phase!r})" for axis, a, phase in axes)
    pushed = "v_fx v_fy v_fz" if cell.across else "v_fx 0.0 v_fz"
    velocity = "v_vx v_vy" if cell.across else "v_vx"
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
            "variable py atom mass*vy\n"
            "compute momentum all reduce/region above sum v_px v_py\n"
            "variable ma atom mass\n"
            "compute carried all reduce/region above sum v_ma\n"
            "variable vx equal c_momentum[1]/(c_carried+1e-30)\n"
            "variable vy equal c_momentum[2]/(c_carried+1e-30)"
        )
        force = "f_deck[1] f_deck[2] f_deck[3]" if cell.across else "f_deck[1] f_deck[3]"  # the particles' force on the mesh
    else:
        deck = "fix wall all wall/gran model hertz tangential history rolling_friction cdt primitive type 1 zplane 0.0 store_force yes"
        measures = (
            "variable vx equal vcm(all,x)\nvariable vy equal vcm(all,y)\n"
            "compute fw all reduce sum f_force_wall[1] f_force_wall[2] f_force_wall[3]\n"
            f"region below block INF INF INF INF INF {bottom!r} units box"
        )
        force = (
            "c_fw[1] c_fw[2] c_fw[3]" if cell.across else "c_fw[1] c_fw[3]"
        )  # the wall's force on the particles (the deck's is its opposite)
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
{properties(m, types)}
pair_style gran model hertz tangential history rolling_friction cdt
pair_coeff * *
timestep {step!r}
fix gravi all gravity {math.hypot(g_t, g_w, g_n)!r} vector {g_t!r} {g_w!r} {g_n!r}
variable w equal {omega!r}
{motion}
fix deck_motion all addforce {pushed}
{deck}
lattice sc {spacing!r} origin 0.5 0.5 0.5
region layer block 0 {cell.side!r} 0 {cell.side!r} 0.0 {top - 1e-12!r} units box
create_atoms 1 region layer
{kinds}
fix integr all nve/sphere
{measures}
{tallies}
fix velocities all ave/time 1 {steps_per_period} {steps_per_period} {velocity} file velocities.txt
fix forces all ave/time 1 {sample} {sample} {force} file forces.txt
thermo_style custom step time atoms v_vx
thermo {steps_per_period}
thermo_modify lost ignore norm no
run {steps_per_period * cell.periods}
print "PASSED {counts}"
print "TOTAL {totals}"
"""  # noqa: E501 (one LIGGGHTS command a line)
