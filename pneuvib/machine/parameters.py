"""Typed, immutable parameter objects of a machine description.

Coordinates: the world frame is z-up and the mechanism moves in the vertical
x–z plane (the paper's Oy is our z). Base pivots lie at z = 0; the platform
pivots lie at z = ``geometry.pivot_height`` at the reference pose. The
platform frame's origin is the platform's centre of mass, at the centre of its
pivot line (an assumption: the paper does not locate the CM).

Each field declares its unit and the values it allows through
:func:`parameter`; :mod:`pneuvib.machine.schema` reads these declarations to
validate a machine file and every override, so the rules live in one place.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Callable, Optional

from pneuvib.exceptions import InputError
from pneuvib.machine import schema


@dataclass(frozen=True)
class Rule:
    """A constraint on a scalar parameter.

    Attributes:
        test: Returns True when a value is allowed.
        description: What is allowed, as shown in error messages.
    """

    test: Callable[[Any], bool]
    description: str


POSITIVE = Rule(lambda x: x > 0 and math.isfinite(x), "a finite number > 0")
NON_NEGATIVE = Rule(lambda x: x >= 0 and math.isfinite(x), "a finite number >= 0")
FINITE = Rule(math.isfinite, "a finite number")


def one_of(*choices: str) -> Rule:
    """Rule that accepts exactly the given strings."""
    return Rule(lambda x: x in choices, "one of " + ", ".join(repr(c) for c in choices))


def some_of(*choices: str) -> Rule:
    """Rule that accepts a list of the given strings that leaves at least one of them out."""
    return Rule(
        lambda x: set(x) <= set(choices) and len(set(x)) < len(choices), "names from " + ", ".join(repr(c) for c in choices) + ", not all"
    )


def parameter(unit: str, rule: Optional[Rule] = None, **kwargs):
    """Declare a dataclass field with its unit and validation rule.

    Args:
        unit: SI unit in brackets' notation, e.g. ``"kg"`` or ``"N/m"``; ``"-"``
            for dimensionless values and ``""`` for text.
        rule: Allowed values; None accepts any value of the field's type.
        **kwargs: Passed to :func:`dataclasses.field` (e.g. ``default``).
    """
    return dataclasses.field(metadata={"unit": unit, "rule": rule}, **kwargs)


@dataclass(frozen=True)
class Plate:
    """A rectangular plate (base or platform).

    Attributes:
        length: Extent along x [m].
        width: Extent along y [m].
        thickness: Extent along z [m].
    """

    length: float = parameter("m", POSITIVE)
    width: float = parameter("m", POSITIVE)
    thickness: float = parameter("m", POSITIVE)


@dataclass(frozen=True)
class Platform(Plate):
    """The vibrating platform (the paper's working organ).

    Attributes:
        mass: Total moving mass of the platform [kg].
    """

    mass: float = parameter("kg", POSITIVE)


@dataclass(frozen=True)
class Geometry:
    """Layout shared by all legs.

    Attributes:
        pivot_height: Height of the platform pivots above the base pivots at
            the reference pose, the paper's H0 [m].
    """

    pivot_height: float = parameter("m", POSITIVE)


@dataclass(frozen=True, kw_only=True)
class Cylinder:
    """What every leg is, planar or spatial: a cylinder of a ``bore``, driven when it has an
    ``actuator``, with its own spring (``stiffness``, or ``charge_pressure`` and ``rod_pressure``)
    and drive (``force_amplitude``, ``phase``) if it says so (see :class:`Leg` for their meaning).
    Its fields are keyword-only, so a leg type adds its pivots after them."""

    name: str = parameter("")
    bore: float = parameter("m", POSITIVE)
    actuator: Optional[str] = parameter("", one_of("lead", "lag"), default=None)
    charge_pressure: Optional[float] = parameter("Pa", POSITIVE, default=None)
    rod_pressure: Optional[float] = parameter("Pa", POSITIVE, default=None)
    stiffness: Optional[float] = parameter("N/m", POSITIVE, default=None)
    force_amplitude: Optional[float] = parameter("N", NON_NEGATIVE, default=None)
    phase: Optional[float] = parameter("rad", FINITE, default=None)

    def __post_init__(self):
        if self.stiffness is not None and self.charge_pressure is not None:
            raise InputError(
                f"legs.{self.name}.stiffness",
                self.stiffness,
                "no value with legs.<name>.charge_pressure, which sets the leg's stiffness too",
            )
        if self.rod_pressure is not None and self.charge_pressure is None:
            raise InputError(
                f"legs.{self.name}.rod_pressure", self.rod_pressure, "a value only with legs.<name>.charge_pressure, the cap side's charge"
            )
        if not self.is_actuator:
            for key in ("force_amplitude", "phase"):
                if getattr(self, key) is not None:
                    raise InputError(
                        f"legs.{self.name}.{key}", getattr(self, key), "a value on an actuator leg only (actuator = 'lead' or 'lag')"
                    )

    @property
    def is_actuator(self) -> bool:
        """True for a driven leg."""
        return self.actuator is not None

    @property
    def piston_area(self) -> float:
        """Piston area of the bore [m²]."""
        return math.pi * self.bore**2 / 4.0


@dataclass(frozen=True)
class Leg(Cylinder):
    """One piston-cylinder leg: revolute at the base, prismatic, revolute at the platform.

    Attributes:
        name: Unique name, e.g. ``"leg1"``.
        base_x: x of the base pivot in the world frame [m] (the pivot is at z = 0).
        platform_x: x of the platform pivot in the platform frame [m].
        depth_y: y of the leg, the same at both pivots [m].
        bore: Cylinder bore diameter [m].
        actuator: ``"lead"`` for F0 (sin ωt + 1), ``"lag"`` for
            F0 (sin(ωt − Δφ) + 1), or None for a passive support.
        charge_pressure: Absolute cap-side pressure at the reference pose
            [Pa]; when given, it sets this leg's stiffness instead of
            ``supports.stiffness`` (see :mod:`pneuvib.pneumatics`).
        rod_pressure: Absolute rod-side pressure at the reference pose [Pa], with
            ``charge_pressure``: the spring then pushes with a preload there instead of resting,
            so supports charged differently hold the platform tilted. Without it the rod side
            is charged to balance the cap side.
        stiffness: This leg's own spring rate [N/m], instead of ``supports.stiffness``
            (not with ``charge_pressure``, which sets it too).
        force_amplitude: This actuator's own F0 [N], instead of ``drive.force_amplitude``.
        phase: This actuator's own lag φ in F0 (sin(ωt − φ) + 1) [rad], instead of 0 for
            ``lead`` and ``drive.phase_offset`` for ``lag``.
    """

    base_x: float = parameter("m", FINITE)
    platform_x: float = parameter("m", FINITE)
    depth_y: float = parameter("m", FINITE)


@dataclass(frozen=True)
class LegMasses:
    """Masses of the parts that move with each leg.

    Attributes:
        cylinder: Cylinder barrel, which turns about the base pivot [kg].
        piston: Piston and rod, which slide in the barrel [kg].
    """

    cylinder: float = parameter("kg", POSITIVE)
    piston: float = parameter("kg", POSITIVE)


@dataclass(frozen=True)
class StrokeLimits:
    """How far every leg may shorten and lengthen from its reference length.

    ASSUMPTION: the paper gives no cylinder strokes. The defaults are a
    25 mm-stroke cylinder (a standard ISO 15552 stroke) at mid-stroke at the
    reference pose, ±12.5 mm: six times the largest stroke the paper's
    2.5 mm × 0.5 mm ellipse needs, and short enough that a Ø32 gas spring
    reaches 100 N/mm below its 10 bar rating (see :class:`Pneumatics`).

    Attributes:
        shortest: Most negative stroke, leg length minus reference length [m].
        longest: Most positive stroke [m].
    """

    shortest: float = parameter("m", Rule(lambda x: x < 0 and math.isfinite(x), "a finite number < 0"), default=-0.0125)
    longest: float = parameter("m", POSITIVE, default=0.0125)


@dataclass(frozen=True)
class Pneumatics:
    """Air and cylinder data of the pneumatic model (all optional in a machine file).

    ASSUMPTIONS, as the paper gives no figures: ISO 15552 cylinders (rods
    Ø12 on Ø32 and Ø16 on Ø40 bores, rated 10 bar), 6 bar shop air, 2 cm³ of
    dead volume per chamber (ports and fittings), and a proportional valve of
    2 dm³/(s bar) sonic conductance.

    Attributes:
        atmospheric_pressure: Absolute ambient pressure [Pa].
        supply_pressure: Gauge supply pressure of the actuators' valves [Pa].
        max_pressure: Highest gauge pressure a chamber may be charged to [Pa].
        polytropic_index: n in p V^n = const [-], 1.0 (isothermal) to 1.4
            (adiabatic). 1.4: at 16 Hz a period (62.5 ms) is far shorter than
            a small chamber's thermal time constant (of the order of seconds),
            so the air has no time to exchange heat with the walls.
        dead_volume: Volume of each chamber beyond the swept bore [m³].
        support_rod_diameter: Rod diameter of the supports [m].
        actuator_rod_diameter: Rod diameter of the actuators [m].
        gas_temperature: Air temperature [K].
        valve_sonic_conductance: ISO 6358 sonic conductance C of the
            actuators' valves [m³/(s Pa)].
        valve_critical_ratio: ISO 6358 critical pressure ratio b [-].
        valve_pressure_band: Pressure error that opens the valve fully [Pa].
    """

    atmospheric_pressure: float = parameter("Pa", POSITIVE, default=101325.0)
    supply_pressure: float = parameter("Pa", POSITIVE, default=6.0e5)
    max_pressure: float = parameter("Pa", POSITIVE, default=10.0e5)
    polytropic_index: float = parameter("-", Rule(lambda n: 1.0 <= n <= 1.4, "a number in [1.0, 1.4]"), default=1.4)
    dead_volume: float = parameter("m³", POSITIVE, default=2.0e-6)
    support_rod_diameter: float = parameter("m", POSITIVE, default=0.012)
    actuator_rod_diameter: float = parameter("m", POSITIVE, default=0.016)
    gas_temperature: float = parameter("K", POSITIVE, default=293.15)
    valve_sonic_conductance: float = parameter("m³/(s Pa)", POSITIVE, default=2.0e-8)
    valve_critical_ratio: float = parameter("-", Rule(lambda b: 0.0 <= b < 1.0, "a number in [0, 1)"), default=0.3)
    valve_pressure_band: float = parameter("Pa", POSITIVE, default=0.3e5)


@dataclass(frozen=True)
class Supports:
    """Spring and damper of every piston-cylinder leg, actuators included.

    Attributes:
        stiffness: Spring rate along the leg [N/m]; the rest length is the
            leg's length at the reference pose.
        damping: Viscous damping along the leg [N s/m].
        model: ``"linear"`` springs, or ``"gas"``: every leg's spring is the
            nonlinear polytropic gas spring of its cylinder, charged to the
            stiffness above (or to the leg's ``charge_pressure``).
    """

    stiffness: float = parameter("N/m", POSITIVE)
    damping: float = parameter("N s/m", NON_NEGATIVE)
    model: str = parameter("", one_of("linear", "gas"), default="linear")


@dataclass(frozen=True)
class Drive:
    """The actuators' forces F_lead = F0 (sin ωt + 1), F_lag = F0 (sin(ωt − Δφ) + 1).

    Attributes:
        force_amplitude: F0 [N].
        phase_offset: Δφ, the lag of the lagging actuator [rad].
        frequency: Drive frequency f, ω = 2π f [Hz].
        eq47_force_amplitude: F0 of the paper's Eq. (47) [N] (optional: the paper's comparison only).
        eq47_phase: Phase of the paper's Eq. (47) [rad] (optional, likewise).
        model: ``"ideal"`` forces, or ``"chamber"``: each actuator's force
            comes from its cap-chamber pressure, fed by a valve that tracks
            the ideal force (:mod:`pneuvib.pneumatics.chamber_drive`).
    """

    force_amplitude: float = parameter("N", NON_NEGATIVE)
    phase_offset: float = parameter("rad", FINITE)
    frequency: float = parameter("Hz", POSITIVE)
    eq47_force_amplitude: Optional[float] = parameter("N", NON_NEGATIVE, default=None)
    eq47_phase: Optional[float] = parameter("rad", FINITE, default=None)
    model: str = parameter("", one_of("ideal", "chamber"), default="ideal")

    @property
    def angular_frequency(self) -> float:
        """ω = 2π f [rad/s]."""
        return 2.0 * math.pi * self.frequency

    @property
    def period(self) -> float:
        """T = 1 / f [s]."""
        return 1.0 / self.frequency


@dataclass(frozen=True)
class Kinematics:
    """The CM path prescribed for the inverse kinematics (paper, section 5).

    Attributes:
        semi_axis_x: x_a [m].
        semi_axis_z: z_a (the paper's y_a) [m].
    """

    semi_axis_x: float = parameter("m", NON_NEGATIVE)
    semi_axis_z: float = parameter("m", NON_NEGATIVE)


@dataclass(frozen=True)
class PaperResults:
    """The paper's Table 2 (ADAMS design of experiment), kept for comparison.

    Attributes:
        trial: Trial number.
        objective: ADAMS "Platform_Xposition" [mm, absolute ADAMS coordinate].
        dv1_force_amplitude: F0 at the optimum [N].
        dv2_phase_offset: Phase offset at the optimum [rad].
        dv3_stiffness_n_per_mm: Stiffness at the optimum [N/mm].
    """

    trial: int = parameter("-")
    objective: float = parameter("mm", FINITE)
    dv1_force_amplitude: float = parameter("N", NON_NEGATIVE)
    dv2_phase_offset: float = parameter("rad", FINITE)
    dv3_stiffness_n_per_mm: float = parameter("N/mm", POSITIVE)


@dataclass(frozen=True)
class Deck:
    """The deck that carries the material: a flat surface on the platform, in the x–z plane.

    ASSUMPTIONS (optional in a machine file; the paper has no deck): the deck is
    the platform's top face, level on it, as long as the platform.

    Attributes:
        inclination: Slope of the deck relative to the platform's x axis, positive when its +x end
            is higher (a deck mounted at a slope) [rad].
        height: The deck surface above the platform frame's origin (its CM) [m]; None takes half
            the platform's thickness, its top face.
        length: Length of the deck along itself [m]; None takes the platform's length.
        width: Width of the deck across itself, the bed's width [m]; None takes the platform's width.
    """

    inclination: float = parameter(
        "rad", Rule(lambda x: math.isfinite(x) and abs(x) < math.pi / 4, "a finite slope in (-π/4, π/4)"), default=0.0
    )
    height: Optional[float] = parameter("m", FINITE, default=None)
    length: Optional[float] = parameter("m", POSITIVE, default=None)
    width: Optional[float] = parameter("m", POSITIVE, default=None)


@dataclass(frozen=True)
class Material:
    """The granular material on the deck, as single particles (a point mass each).

    ASSUMPTIONS (optional in a machine file): a dry sand-like material, μ = 0.5 for stick and slide,
    e = 0 (no bounce), 2 mm particles.

    Attributes:
        friction: Coulomb μ, one coefficient for stick and slide [-].
        restitution: Newton's coefficient e on the normal relative velocity at impact, in [0, 1) [-].
        particle_size: Particle diameter [m] (for screening).
        youngs_modulus: The particles' Young's modulus, for DEM (``pneuvib dem``) [Pa]; ASSUMPTION
            50 MPa, a soft value that keeps the time step long (rigid grains are some 50 GPa: the
            conveying hardly depends on it where contacts are short against the period).
        poisson_ratio: Their Poisson's ratio, for DEM [-].
        rolling_friction: Their rolling resistance coefficient μ_r (LIGGGHTS' cdt model: a
            torque μ_r R F_n against rolling), for DEM [-]; without it spheres roll freely.
    """

    friction: float = parameter("-", POSITIVE, default=0.5)
    restitution: float = parameter("-", Rule(lambda e: 0.0 <= e < 1.0, "a number in [0, 1)"), default=0.0)
    particle_size: float = parameter("m", POSITIVE, default=0.002)
    youngs_modulus: float = parameter("Pa", POSITIVE, default=5e7)
    poisson_ratio: float = parameter("-", Rule(lambda x: 0.0 <= x < 0.5, "a number in [0, 0.5)"), default=0.3)
    rolling_friction: float = parameter("-", NON_NEGATIVE, default=0.3)


@dataclass(frozen=True)
class Screen:
    """A square-mesh screen deck (optional: without it the deck only conveys).

    Attributes:
        aperture: Clear opening w of a mesh [m].
        wire_diameter: Wire diameter c [m].
        open_area: The open share of the mesh's area [-]; None derives it from the square mesh,
            (w / (w + c))².
    """

    aperture: float = parameter("m", POSITIVE)
    wire_diameter: float = parameter("m", POSITIVE)
    open_area: Optional[float] = parameter("-", Rule(lambda x: 0.0 < x < 1.0, "a fraction in (0, 1)"), default=None)

    @property
    def open_fraction(self) -> float:
        """``open_area``, or the square mesh's (w / (w + c))² [-]."""
        return (self.aperture / (self.aperture + self.wire_diameter)) ** 2 if self.open_area is None else self.open_area

    def passage_probability(self, size):
        """Gaudin's probability that a particle of ``size`` [m] (a number or an array) passes at one
        trial, A₀ (1 − d / w)² below the aperture and 0 above it, A₀ the open fraction; with A₀ the
        square mesh's it is ((w − d) / (w + c))² [-]."""
        import numpy as np

        return self.open_fraction * np.clip(1.0 - np.asarray(size, dtype=float) / self.aperture, 0.0, 1.0) ** 2


def _increasing(values) -> bool:
    return all(v > 0.0 for v in values[1:]) and values[0] >= 0.0 and all(b > a for a, b in zip(values, values[1:]))


def _cumulative(values) -> bool:
    return values[0] == 0.0 and values[-1] == 1.0 and all(b >= a for a, b in zip(values, values[1:]))


@dataclass(frozen=True)
class Load:
    """A load the platform carries, lumped: the bed of material on the deck (``pneuvib screen
    --loaded`` writes it from the bed's holdup). Platform frame: x along the platform, z up from its
    origin (the empty platform's CM), y = 0, in the machine's plane.

    Attributes:
        mass: The load's mass [kg].
        x: Its centre of mass along the platform's x [m].
        z: Its centre of mass above the platform's origin [m].
        inertia: Its moment of inertia about its own centre of mass and the y axis [kg m²]; it is
            taken as a sheet in the deck's plane for the other axes.
    """

    mass: float = parameter("kg", POSITIVE)
    x: float = parameter("m", FINITE, default=0.0)
    z: float = parameter("m", FINITE, default=0.0)
    inertia: float = parameter("kg m^2", NON_NEGATIVE, default=0.0)

    @classmethod
    def lumped(cls, masses, x, z) -> Optional["Load"]:
        """Point masses [kg] at (x, z) [m] in the platform frame as one load: their total, their
        centre and their moment of inertia about y there; None where there is no mass."""
        import numpy as np

        masses, x, z = (np.asarray(a, dtype=float) for a in (masses, x, z))
        total = float(masses.sum())
        if not total > 0.0:
            return None
        centre_x, centre_z = float(masses @ x / total), float(masses @ z / total)
        return cls(total, centre_x, centre_z, float(masses @ ((x - centre_x) ** 2 + (z - centre_z) ** 2)))

    def overrides(self) -> dict:
        """The machine-file values that carry this load (``Machine.with_overrides``)."""
        return {"load.mass": self.mass, "load.x": self.x, "load.z": self.z, "load.inertia": self.inertia}


@dataclass(frozen=True)
class Feed:
    """The material fed to the deck at its feed end (optional: screening needs it).

    Attributes:
        mass_flow: The feed rate ṁ [kg/s].
        sizes: Sieve sizes, increasing (the first may be 0) [m].
        passing: The cumulative mass fraction finer than each size, the sieve analysis: rising
            from 0 at the first size to 1 at the last [-].
        bulk_density: The bed's bulk density ρ_bulk [kg/m³].
        particle_density: The particles' own density [kg/m³].
    """

    mass_flow: float = parameter("kg/s", POSITIVE)
    sizes: tuple[float, ...] = parameter("m", Rule(_increasing, "sizes that increase, from 0 or more"))
    passing: tuple[float, ...] = parameter("-", Rule(_cumulative, "fractions that rise from 0 at the first size to 1 at the last"))
    bulk_density: float = parameter("kg/m^3", POSITIVE, default=1600.0)
    particle_density: float = parameter("kg/m^3", POSITIVE, default=2650.0)

    def __post_init__(self):
        """Checks that span fields.

        Raises:
            InputError: ``passing`` and ``sizes`` of different lengths, or a bulk density
                above the particles'.
        """
        if len(self.passing) != len(self.sizes):
            raise InputError("feed.passing", list(self.passing), f"one fraction per size, {len(self.sizes)} of them")
        if not self.bulk_density < self.particle_density:
            raise InputError(
                "feed.bulk_density",
                self.bulk_density,
                f"a density below the particles', feed.particle_density = {self.particle_density} [kg/m^3]",
            )


class DeckCarrier:
    """The deck's resolved size, for a machine (planar or spatial) with ``platform`` and ``deck``."""

    @property
    def deck_length(self) -> float:
        """The deck's length [m] (``deck.length``, or the platform's)."""
        return self.platform.length if self.deck.length is None else self.deck.length

    @property
    def deck_width(self) -> float:
        """The deck's width [m] (``deck.width``, or the platform's)."""
        return self.platform.width if self.deck.width is None else self.deck.width

    @property
    def deck_height(self) -> float:
        """The deck surface above the platform frame's origin [m] (``deck.height``, or the top face)."""
        return self.platform.thickness / 2.0 if self.deck.height is None else self.deck.height

    def _check_deck(self) -> None:
        """The deck within the platform and a screen's aperture larger than the particle.

        Raises:
            InputError: Naming the key.
        """
        if self.deck.length is not None and self.deck.length > self.platform.length:
            raise InputError("deck.length", self.deck.length, f"a length up to the platform's, {self.platform.length} m [m]")
        if self.deck.width is not None and self.deck.width > self.platform.width:
            raise InputError("deck.width", self.deck.width, f"a width up to the platform's, {self.platform.width} m [m]")
        if self.screen is not None and not self.screen.aperture > self.material.particle_size:
            raise InputError(
                "screen.aperture",
                self.screen.aperture,
                f"an aperture larger than the particle, material.particle_size = {self.material.particle_size} m [m]",
            )


@dataclass(frozen=True)
class Machine(DeckCarrier):
    """A complete machine description, as read from a machine TOML file.

    Build one with :func:`pneuvib.machine.load_machine`; derive variants with
    :meth:`with_overrides`.

    Attributes:
        platform: The vibrating platform.
        base: The fixed base plate.
        geometry: Layout shared by the legs.
        legs: The legs, in file order.
        leg_masses: Masses moving with each leg.
        supports: Spring and damper of every leg.
        drive: Actuator forces.
        kinematics: The paper's section-5 CM path, the inverse kinematics' default (optional: None
            for a machine that is not the paper's; ``pneuvib kinematics`` then takes ``--ellipse``).
        paper_results: The paper's optimisation result (optional: None for a machine that is not
            the paper's; the paper problem then compares with nominal only).
        stroke_limits: Stroke range of every leg (optional in the file; see
            :class:`StrokeLimits` for the assumed default). The cylinders'
            stroke is its length, the reference pose at mid-stroke.
        pneumatics: Air and cylinder data (optional; see :class:`Pneumatics`).
        deck: The deck (optional; see :class:`Deck`).
        material: The material on it (optional; see :class:`Material`).
        screen: The screen mesh, or None for a conveying deck (optional).
        feed: The material fed to the deck, or None (optional; ``pneuvib screen`` needs it).
        load: A load the platform carries (the bed of material), or None (optional).
    """

    platform: Platform
    base: Plate
    geometry: Geometry
    legs: tuple[Leg, ...]
    leg_masses: LegMasses
    supports: Supports
    drive: Drive
    kinematics: Optional[Kinematics] = None
    paper_results: Optional[PaperResults] = None
    stroke_limits: StrokeLimits = StrokeLimits()
    pneumatics: Pneumatics = Pneumatics()
    deck: Deck = Deck()
    material: Material = Material()
    screen: Optional[Screen] = None
    feed: Optional[Feed] = None
    load: Optional[Load] = None

    def __post_init__(self):
        """Checks that span fields: pivots on their plates, unique leg names, legs of non-zero length.

        Raises:
            InputError: Naming the leg's key.
        """
        names = [leg.name for leg in self.legs]
        for leg in self.legs:
            for key, value, plate, size in (
                (f"legs.{leg.name}.base_x", leg.base_x, "base", self.base.length),
                (f"legs.{leg.name}.platform_x", leg.platform_x, "platform", self.platform.length),
                (f"legs.{leg.name}.depth_y", leg.depth_y, "platform", self.platform.width),
            ):
                if not abs(value) <= size / 2.0:
                    raise InputError(key, value, f"a pivot on the {plate} plate, within ±{size / 2.0:g} m [m]")
            if names.count(leg.name) > 1:
                raise InputError(f"legs.{leg.name}.name", leg.name, "a name used by one leg only")
            length = math.hypot(leg.platform_x - leg.base_x, self.geometry.pivot_height)
            if not length > 0.0:
                raise InputError(f"legs.{leg.name}", f"length {length} m", "a leg length > 0 (base and platform pivots must differ)")
        self._check_deck()

    def leg(self, name: str) -> Leg:
        """The leg called ``name``.

        Raises:
            InputError: No leg has that name.
        """
        for leg in self.legs:
            if leg.name == name:
                return leg
        raise InputError.unknown(f"legs.{name}", [f"legs.{leg.name}" for leg in self.legs])

    def with_overrides(self, overrides) -> "Machine":
        """A copy with dotted-key overrides applied, validated again.

        Args:
            overrides: Mapping or iterable of ``"KEY=VALUE"`` strings, e.g.
                ``["supports.stiffness=7e4", "legs.leg1.bore=0.03"]``.
        """
        return schema.build(Machine, schema.apply_overrides(Machine, self.to_dict(), overrides))

    def to_dict(self) -> dict:
        """The description as nested plain data, shaped like the TOML file."""
        return schema.plain_data(self)
