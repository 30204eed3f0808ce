"""A strip of the deck as a LIGGGHTS input, in the deck's own frame: fed at one end or laid with a layer.

The box is the deck's own frame, D, periodic across the deck (y) and open along and normal to it,
in which the deck (a plate, or the screen's square wire mesh, with a back wall at the feed end) is
a fixed ``fix mesh/surface/stress``. The strip's inertial frame X sees the deck at X = c(t) + Q(t) D
(:class:`DemStrip`), so a particle of mass m feels in the deck frame, besides its contacts, the
exact body force of a frame in rigid motion,

    m [G(t) − Ω̇ × r − Ω × (Ω × r) − 2 Ω × v],  G = Qᵀ (g − c̈),  [Ω]× = Qᵀ Q̇,

with r and v its position and velocity in the deck frame: gravity and the deck's translation (G),
and its rotation's Euler, centrifugal and Coriolis forces. The strip is periodic across the deck,
so r is taken on its centre line, (x, 0, z): exact for a planar machine's deck, which turns about
y only; a spatial machine's roll and yaw move its deck's points across it differently, and the
strip stands for the deck's centre line (w = 0). Each coefficient is a Fourier series of
the steady state's samples (an equal-style variable), the force one atom-style variable a
component, linear in r and v (``fix addforce``). A moving mesh (``fix move/mesh``) would do the
same at about 90 ns per triangle and step, a millisecond a step for a screen's wires.

The particles are fed by ``fix insert/rate/region`` above the feed end at the feed's mass rate and
size classes (mass shares), or laid by ``fix insert/pack``. Fixed planes count and remove what
leaves (``fix massflow/mesh``, each writing every particle's diameter as it crosses): one under the
deck (the particles that passed the mesh), one past the discharge end (the overs) and one past the
back wall (spilt); the particles then fall out of the box, which removes them (the fix's own
``delete_atoms`` crashes LIGGGHTS 3.8 once two of them delete in one step). ``fix ave/spatial`` averages the particles' velocity along the deck and their
mass density in bins along it every period; ``fix ave/time`` averages the mesh's force and moment
about the deck's centre over each 64th of a period, from every step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pneuvib.dem.deck_meshes import plate, stl, wall, wire_mesh
from pneuvib.dem.dem_engine import DemStrip
from pneuvib.dem.liggghts_cell import FORCE_SAMPLES, properties, steps_per_period
from pneuvib.ellipse.harmonics import fourier

PROFILE_SAMPLES = 16  # profile samples a period
BACK_WALL = 8.0  # the back wall's height in the largest diameters
FEED_ZONE = 6.0  # the feed zone's length and height in the largest diameters
TILE = 2.0  # plates in tiles of at most this many largest diameters along the deck
NEGLIGIBLE = 1e-9  # a coefficient below this share of its kind's largest is left out
FINE = 64  # samples a period of the frame's motion
TRUNCATION = 1e-6  # a harmonic below this share of its series' largest is left out


def prime_seeds(count: int, start: int = 15485863) -> list[int]:
    """``count`` primes from ``start`` on: LIGGGHTS takes a distinct prime above 10 000 as each random seed."""
    seeds, n = [], start
    while len(seeds) < count:
        if all(n % p for p in range(2, math.isqrt(n) + 1)):
            seeds.append(n)
        n += 1
    return seeds


def strip_steps(strip: DemStrip) -> tuple[int, float]:
    """(time steps a period, the step [s]) of ``strip``."""
    return steps_per_period(2.0 * math.pi / strip.angular_frequency, strip.step)


def _f(value) -> str:
    """A number as LIGGGHTS reads it."""
    return repr(float(value))


def series_expression(mean: float, coefficients: np.ndarray, omega: float, lead: float = 0.0) -> str:
    """A LIGGGHTS equal-style expression of mean + Σ Re(C_m e^{imω(t + lead)}), m = 1, 2, …, its terms
    below ``TRUNCATION`` of the largest left out (each costs LIGGGHTS' parser a microsecond a step)."""
    scale = max(abs(mean), float(np.max(np.abs(coefficients))) if len(coefficients) else 0.0)
    terms = [_f(mean)] if abs(mean) > TRUNCATION * scale else []
    for m, value in enumerate(coefficients, start=1):
        if abs(value) > TRUNCATION * scale:
            shifted = value * np.exp(1j * m * omega * lead)
            terms.append(f"({_f(shifted.real)})*cos({_f(m * omega)}*time)-({_f(shifted.imag)})*sin({_f(m * omega)}*time)")
    return "+".join(terms) if terms else "0.0"


def frame_motion(strip: DemStrip) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The deck frame's motion over a period: (times (n,) [s], G = Qᵀ (g − c̈) (n, 3) [m/s²], the body angular
    velocity Ω (n, 3) [rad/s], [Ω]× = Qᵀ Q̇, and its rate Ω̇ (n, 3) [rad/s²]); c̈, Q̇ and Ω̇ from the
    Fourier series of the samples."""
    omega = strip.angular_frequency
    centre_mean, centre = fourier(strip.times, strip.centre, omega)
    rotation_mean, rotation = fourier(strip.times, strip.rotation.reshape(-1, 9), omega)
    times = 2.0 * np.pi * np.arange(FINE) / (FINE * omega)  # products of the series, sampled finely enough not to alias
    m = np.arange(1, len(centre) + 1)
    phases = np.exp(1j * omega * np.outer(times, m))  # (n, order)
    q = (rotation_mean + np.real(phases @ rotation)).reshape(-1, 3, 3)
    q_dot = np.real(phases @ (1j * omega * m[:, None] * rotation)).reshape(-1, 3, 3)
    acceleration = np.real(phases @ (-((omega * m[:, None]) ** 2) * centre))
    spin = np.einsum("nji,njk->nik", q, q_dot)  # Qᵀ Q̇ = [Ω]×
    body = 0.5 * np.stack([spin[:, 2, 1] - spin[:, 1, 2], spin[:, 0, 2] - spin[:, 2, 0], spin[:, 1, 0] - spin[:, 0, 1]], axis=1)
    _, body_series = fourier(times, body, omega, len(centre))
    body_rate = np.real(phases @ (1j * omega * m[:, None] * body_series))
    gravity = np.einsum("nji,nj->ni", q, np.asarray(strip.gravity)[None, :] - acceleration)
    return times, gravity, body, body_rate


def body_force(strip: DemStrip, step: float) -> list[str]:
    """The LIGGGHTS commands of the deck frame's body force m [G − Ω̇ × r − Ω × (Ω × r) − 2 Ω × v]: each
    nonzero component of G, Ω and Ω̇ a Fourier series (an equal-style variable), evaluated once a step
    into ``fix ave/time`` (LIGGGHTS' parser takes microseconds a term, each time a variable is named),
    a step ahead since the force reads it in the next step; each component of the force an atom-style
    variable of them, and ``fix addforce``."""
    times, gravity, body, rate = frame_motion(strip)
    omega = strip.angular_frequency
    lines, names = [], {}
    for kind, samples in (("g", gravity), ("w", body), ("d", rate)):
        scale = float(np.max(np.abs(samples)))
        for i, axis in enumerate("xyz"):
            if np.max(np.abs(samples[:, i])) <= NEGLIGIBLE * scale or scale == 0.0:
                continue  # nought throughout (a planar deck's turns about x and z)
            mean, series = fourier(times, samples[:, i : i + 1], omega)
            lines.append(f"variable {kind}{axis} equal {series_expression(mean[0], series[:, 0], omega, step)}")
            names[kind + axis] = f"f_frame[{len(names) + 1}]"
    lines.append(f"fix frame all ave/time 1 1 1 {' '.join('v_' + name for name in names)}")

    def term(name: str) -> str:
        return names.get(name, "")

    def cross(a: list[str], b: list[str]) -> list[str]:
        """(a × b) componentwise, as sums of products of the nonzero parts."""
        pairs = [((1, 2), (2, 1)), ((2, 0), (0, 2)), ((0, 1), (1, 0))]
        out = []
        for (i, j), (k, l) in pairs:
            plus = f"{a[i]}*{b[j]}" if a[i] and b[j] else ""
            minus = f"{a[k]}*{b[l]}" if a[k] and b[l] else ""
            out.append("+".join(filter(None, [plus, f"-{minus}" if minus else ""])).replace("+-", "-"))
        return out

    spin = [term("w" + a) for a in "xyz"]
    spin_rate = [term("d" + a) for a in "xyz"]
    position, velocity = ["x", "", "z"], ["vx", "vy", "vz"]  # the strip's centre line: see the module
    euler = cross(spin_rate, position)
    inner = cross(spin, position)
    centrifugal = cross(spin, [f"({e})" if e else "" for e in inner])
    coriolis = cross(spin, velocity)
    components = []
    for i, axis in enumerate("xyz"):
        parts = [term("g" + axis)]
        parts += [f"-({euler[i]})" if euler[i] else "", f"-({centrifugal[i]})" if centrifugal[i] else ""]
        parts += [f"-2*({coriolis[i]})" if coriolis[i] else ""]
        parts = [p for p in parts if p]
        if parts:
            lines.append(f"variable f{axis} atom mass*({'+'.join(parts).replace('+-', '-')})")
        components.append(f"v_f{axis}" if parts else "0.0")
    return lines + [f"fix body all addforce {' '.join(components)}"]


def deck_triangles(strip: DemStrip) -> list:
    """The deck's surface at the mean pose in the strip's frame: the plate or the wire mesh over
    [low, high] × [−W/2, W/2] and a back wall at the feed end."""
    half, tile = strip.width / 2.0, TILE * strip.material.diameter
    if strip.aperture:
        surface = wire_mesh(strip.low, strip.high, -half, half, strip.aperture, strip.wire, tile)
    else:
        surface = plate(strip.low, strip.high, -half, half, tile=tile)
    back = strip.low if strip.feed_end < 0 else strip.high
    return surface + wall(back, -half, half, 0.0, BACK_WALL * strip.material.diameter)


@dataclass(frozen=True)
class StripLayout:
    """Where the strip's input put things.

    Attributes:
        height: The box's height normal to the deck, the profile's bins' depth [m].
        catch: The counting planes' height, below the deck [m]: what crossed them has left the deck.
    """

    height: float
    catch: float


def strip_files(strip: DemStrip) -> tuple[dict[str, str], StripLayout]:
    """(the strip's input and meshes, file name → text; where it put things)."""
    dmax = strip.material.diameter
    half, tile = strip.width / 2.0, TILE * dmax
    highest, catch = 0.0, -1.5 * dmax  # the deck is the plane z = 0 of its own frame
    before, after = 3.0 * dmax, 12.0 * dmax  # the box past the feed end and the discharge end
    x0, x1 = (strip.low - before, strip.high + after) if strip.feed_end < 0 else (strip.low - after, strip.high + before)
    steps, step = strip_steps(strip)
    layers = 1
    if strip.feed_rate <= 0.0:
        per_layer = max(1, int(((strip.high - strip.low) / strip.lattice)) * int(strip.width / strip.lattice))
        layers = max(1, math.ceil(strip.particles / per_layer))
    fill_top = highest + 0.6 * dmax + layers * max(strip.lattice, 1.2 * dmax)
    feed_low = highest + 2.0 * dmax
    top = max(fill_top, feed_low + FEED_ZONE * dmax) + 20.0 * dmax
    box = f"{_f(x0)} {_f(x1)} {_f(-half)} {_f(half)} {_f(catch - 2.0 * dmax)} {_f(top)}"
    diameters, shares = strip.diameters, strip.mass_shares
    types = len(diameters)
    seeds = prime_seeds(types + 2)  # the templates', the distribution's and the insertion's
    templates = "\n".join(
        f"fix pt{t} all particletemplate/sphere {seeds[t - 1]} atom_type {t} density constant "
        f"{_f(strip.material.density)} radius constant {_f(d / 2.0)}"
        for t, d in enumerate(diameters, start=1)
    )
    weights = " ".join(f"pt{t} {_f(w)}" for t, w in enumerate(shares, start=1))
    limit = "INF" if strip.particles <= 0 else str(int(strip.particles))
    if strip.feed_rate > 0.0:
        feed_x = (
            (strip.low + dmax, strip.low + dmax + FEED_ZONE * dmax)
            if strip.feed_end < 0
            else (strip.high - dmax - FEED_ZONE * dmax, strip.high - dmax)
        )
        zone = f"{_f(feed_x[0])} {_f(feed_x[1])} {_f(-half)} {_f(half)} {_f(feed_low)} {_f(feed_low + FEED_ZONE * dmax)}"
        every = max(steps // 4, 1)
        fill = (
            f"region feedzone block {zone} units box\n"
            f"fix ins all insert/rate/region seed {seeds[-1]} distributiontemplate pdd nparticles {limit} massrate {_f(strip.feed_rate)} "
            f"insert_every {every} overlapcheck yes all_in yes vel constant 0.0 0.0 0.0 region feedzone"
        )
    else:
        zone = f"{_f(strip.low + dmax)} {_f(strip.high - dmax)} {_f(-half)} {_f(half)} {_f(highest + 0.6 * dmax)} {_f(fill_top)}"
        fill = (
            f"region layer block {zone} units box\n"
            f"fix ins all insert/pack seed {seeds[-1]} distributiontemplate pdd insert_every once overlapcheck yes all_in yes "
            f"particles_in_region {int(strip.particles)} region layer"
        )
    motion = body_force(strip, step)
    sample = steps // FORCE_SAMPLES
    spacing = steps // PROFILE_SAMPLES
    bin_width = (strip.high - strip.low) / strip.bins
    playback = steps // strip.frames if strip.frames else 0
    played = min(strip.periods, 8) if strip.frames else 0  # the snapshots' periods, the run's last
    runs = f"run {steps * (strip.periods - played)}\n" if strip.periods > played else ""
    if played:
        runs += f"dump frames all custom {playback} frames.txt id type x y z\nrun {steps * played}\n"
    text = f"""# pneuvib DEM strip of the deck over s = {strip.low:+.6f} .. {strip.high:+.6f} m
atom_style granular
atom_modify map array
boundary f p f
newton off
communicate single vel yes
units si
region box block {box} units box
create_box {types} box
neighbor {_f(0.5 * dmax)} bin
neigh_modify delay 0
{properties(strip.material, types)}
pair_style gran model hertz tangential history rolling_friction cdt
pair_coeff * *
timestep {_f(step)}
fix deck all mesh/surface/stress file deck.stl type 1 stress on reference_point 0.0 0.0 0.0
fix catch all mesh/surface file catch.stl type 1
fix overs_plane all mesh/surface file overs.stl type 1
fix spill_plane all mesh/surface file spill.stl type 1
fix wall all wall/gran model hertz tangential history rolling_friction cdt mesh n_meshes 1 meshes deck
{chr(10).join(motion)}
{templates}
fix pdd all particledistribution/discrete {seeds[-2]} {types} {weights}
{fill}
fix passed all massflow/mesh mesh catch vec_side 0.0 0.0 -1.0 count once file passed.txt
fix overs all massflow/mesh mesh overs_plane vec_side 0.0 0.0 -1.0 count once file overs.txt
fix spill all massflow/mesh mesh spill_plane vec_side 0.0 0.0 -1.0 count once file spill.txt
fix integr all nve/sphere
fix profile all ave/spatial {spacing} {PROFILE_SAMPLES} {steps} x {_f(strip.low)} {_f(bin_width)} vx density/mass units box file profile.txt
fix forces all ave/time 1 {sample} {sample} f_deck[1] f_deck[2] f_deck[3] f_deck[4] f_deck[5] f_deck[6] file forces.txt
dump census all custom {steps} census.txt id type z
thermo_style custom step time atoms
thermo {steps}
thermo_modify lost ignore norm no
{runs}"""  # noqa: E501 (one LIGGGHTS command a line)
    # under the deck: what passed; past the discharge end: the overs; past the feed end, over the back wall: spilt
    upstream, downstream = ((x0, strip.low), (strip.high, x1)) if strip.feed_end < 0 else ((strip.high, x1), (x0, strip.low))
    files = {
        "in.strip": text,
        "deck.stl": stl(deck_triangles(strip)),
        "catch.stl": stl(plate(strip.low, strip.high, -half, half, catch, tile), "catch"),
        "overs.stl": stl(plate(*downstream, -half, half, catch, tile), "overs"),
        "spill.stl": stl(plate(*upstream, -half, half, catch, tile), "spill"),
    }
    return files, StripLayout(top - (catch - 2.0 * dmax), catch)
