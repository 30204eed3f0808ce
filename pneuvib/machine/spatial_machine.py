"""A spatial (6-DOF) machine: a platform on universal–prismatic–spherical legs placed in 3-D.

A spatial machine file says ``mobility = "spatial"`` at its top and gives each
leg in 3-D: ``base = [x, y, z]``, the base pivot in the world frame [m], and
``platform = [x, y, z]``, the platform pivot in the platform frame [m] (its
origin the platform's CM, its axes the world's at the reference pose). At the
reference pose the platform is level with its CM at (0, 0,
``geometry.pivot_height``) and every spring is at rest. World frame z up. The
other sections are the planar file's (platform, base, geometry, leg masses,
supports, drive, stroke limits, pneumatics); the planar machine's paper
sections do not apply.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

from pneuvib.exceptions import InputError
from pneuvib.machine import schema
from pneuvib.machine.parameters import (
    PaperResults,
    Cylinder,
    Deck,
    DeckCarrier,
    Drive,
    Feed,
    Geometry,
    Kinematics,
    LegMasses,
    Load,
    Material,
    Plate,
    Platform,
    Pneumatics,
    Screen,
    StrokeLimits,
    Supports,
    one_of,
    parameter,
    some_of,
)

MOBILITIES = ("planar", "spatial")
COORDINATES = ("x", "y", "z", "rx", "ry", "rz")  # the platform's: its CM [m] and its attitude's rotation vector [rad]


@dataclass(frozen=True)
class SpatialLeg(Cylinder):
    """One leg of a spatial machine: universal at the base, prismatic, spherical at the platform.

    Attributes:
        name: Unique name.
        base: The base pivot in the world frame [m].
        platform: The platform pivot in the platform frame [m].
        bore: Cylinder bore diameter [m].
        actuator: ``"lead"`` for F0 (sin ωt + 1), ``"lag"`` for F0 (sin(ωt − Δφ) + 1), or None for
            a support.
        charge_pressure, rod_pressure, stiffness, force_amplitude, phase: A leg's own spring and an
            actuator's own drive, as a planar leg's (:class:`~pneuvib.machine.parameters.Leg`).
    """

    base: tuple[float, float, float] = parameter("m")
    platform: tuple[float, float, float] = parameter("m")

    # A pivot's components, as a planar leg's base_x and platform_x [m]: overrides set them as
    # legs.<name>.base_x, … (:func:`~pneuvib.machine.schema.apply_overrides`).
    base_x = property(lambda self: self.base[0])
    base_y = property(lambda self: self.base[1])
    platform_x = property(lambda self: self.platform[0])
    platform_y = property(lambda self: self.platform[1])


@dataclass(frozen=True)
class SpatialMachine(DeckCarrier):
    """A complete spatial machine description, as read from a machine file with
    ``mobility = "spatial"`` (see the module).

    Attributes:
        mobility: ``"spatial"``.
        platform, base: The plates (their length along x, width along y).
        geometry: ``pivot_height``, the platform CM's height at the reference pose [m].
        legs: The legs.
        leg_masses, supports, drive, stroke_limits, pneumatics: As in a planar machine.
        deck, material: As in a planar machine (optional): the deck on the platform's top, sloped
            by ``deck.inclination`` about the platform's y axis (its +x end up), as long as
            ``deck.length`` along x and as wide as the platform.
        screen, feed: As in a planar machine (optional): the deck's mesh and the material fed to
            it (``pneuvib dem --feed`` feeds a strip of the deck at its rate).
        paper_results: As in a planar machine (optional): a published optimum of F0, Δφ and k,
            which ``optimize --problem paper`` solves beside its own.
        kinematics: As in a planar machine (optional): a CM path in the world x–z plane, the
            default of ``kinematics --ellipse`` and ``optimize --target``.
        load: As in a planar machine (optional): a lumped load on the platform, in its x–z plane
            (``screen --loaded`` sets it from the bed, where the deck moves in that plane).
        held: The platform's coordinates that guides hold at their reference values, from y, rx,
            ry and rz (the rotation vector's; x and z stay free), at least two of the turns:
            ["y", "rx", "rz"] keeps the platform moving in the x–z plane, as a planar machine's.
            Empty by default: all six are free.
    """

    mobility: str = parameter("", one_of("spatial"))
    platform: Platform
    base: Plate
    geometry: Geometry
    legs: tuple[SpatialLeg, ...]
    leg_masses: LegMasses
    supports: Supports
    drive: Drive
    stroke_limits: StrokeLimits = StrokeLimits()
    pneumatics: Pneumatics = Pneumatics()
    deck: Deck = Deck()
    material: Material = Material()
    screen: Optional[Screen] = None
    feed: Optional[Feed] = None
    paper_results: Optional[PaperResults] = None
    kinematics: Optional[Kinematics] = None
    load: Optional[Load] = None
    held: tuple[str, ...] = parameter("", some_of(*COORDINATES), default=())

    def __post_init__(self):
        """Pivots on their plates, unique leg names, legs of non-zero length.

        Raises:
            InputError: Naming the leg's key.
        """
        names = [leg.name for leg in self.legs]
        for leg in self.legs:
            if names.count(leg.name) > 1:
                raise InputError(f"legs.{leg.name}.name", leg.name, "a name used by one leg only")
            for key, point, plate in (
                (f"legs.{leg.name}.base", leg.base, self.base),
                (f"legs.{leg.name}.platform", leg.platform, self.platform),
            ):
                if not (abs(point[0]) <= plate.length / 2.0 and abs(point[1]) <= plate.width / 2.0):
                    raise InputError(
                        key, list(point), f"a pivot on the plate, |x| <= {plate.length / 2.0:g} m and |y| <= {plate.width / 2.0:g} m"
                    )
            if not self.leg_vector(leg) != (0.0, 0.0, 0.0):
                raise InputError(f"legs.{leg.name}", "length 0 m", "a leg length > 0 (base and platform pivots must differ)")
        if self.held and ({"x", "z"} & set(self.held) or sum(name not in self.held for name in COORDINATES[3:]) > 1):
            raise InputError(
                "held",
                list(self.held),
                "none, or names from 'y', 'rx', 'ry', 'rz' with at least two of the turns (x and z stay free, for the CM's "
                "ellipse in the x-z plane; a held platform turns about one axis at most)",
            )
        self._check_deck()

    def with_overrides(self, overrides) -> "SpatialMachine":
        """A copy with dotted-key overrides applied, validated again (as :meth:`Machine.with_overrides`);
        a pivot's component by ``legs.<name>.base_x`` (``_y``, ``_z``, and ``platform_…``) too."""
        return schema.build(SpatialMachine, schema.apply_overrides(SpatialMachine, self.to_dict(), overrides))

    def to_dict(self) -> dict:
        """The description as nested plain data, shaped like the TOML file."""
        return schema.plain_data(self)

    @property
    def free_coordinates(self) -> tuple[int, ...]:
        """The places among :data:`COORDINATES` of the platform's coordinates that are not ``held``."""
        return tuple(i for i, name in enumerate(COORDINATES) if name not in self.held)

    def leg_vector(self, leg: SpatialLeg) -> tuple[float, float, float]:
        """From the base pivot to the platform pivot at the reference pose, world frame [m]."""
        return tuple(p + c - b for p, c, b in zip(leg.platform, (0.0, 0.0, self.geometry.pivot_height), leg.base))


PLANE_HELD = ("y", "rx", "rz")  # what a planar machine's platform does not do: its spatial twin holds them


def spatial_twin_data(data: dict) -> dict:
    """A planar machine's file data (:meth:`~pneuvib.machine.parameters.Machine.to_dict`) written as
    a spatial machine's: ``mobility = "spatial"``, each leg's pivots at its depth, base
    (base_x, depth_y, 0) and platform (platform_x, depth_y, 0), and :data:`PLANE_HELD` held, so that
    its platform moves in the x–z plane as the planar machine's does; every other value as it is."""
    twin = {"mobility": "spatial", "held": list(PLANE_HELD)}
    twin.update({key: value for key, value in data.items() if key not in ("mobility", "legs")})
    twin["legs"] = []
    for leg in data["legs"]:
        leg = dict(leg)
        base_x, platform_x, depth = leg.pop("base_x"), leg.pop("platform_x"), leg.pop("depth_y")
        twin["legs"].append({**leg, "base": [base_x, depth, 0.0], "platform": [platform_x, depth, 0.0]})
    return twin
