"""Reading machine TOML files into validated :class:`Machine` objects.

A machine file has one table per section of :class:`Machine` and one
``[[legs]]`` entry per leg; ``reference_machine.toml`` beside this module is
the reference machine and the default everywhere. Any value can be overridden
with a dotted key: ``supports.stiffness=7e4``, ``leg_masses.piston=1e-6`` or,
for one leg, ``legs.leg1.bore=0.03``. :func:`save_machine` writes a machine,
with overrides applied, back in the same format.
"""

from __future__ import annotations

import tomllib
from collections.abc import Iterable, Mapping, Sequence
from importlib import resources
from pathlib import Path
from typing import Any, Optional, Union

from pneuvib.machine.plausibility import warn_implausible
from pneuvib.atomic_file import atomic_path
from pneuvib.exceptions import InputError
from pneuvib.machine import schema
from pneuvib.machine.parameters import Machine
from pneuvib.machine.spatial_machine import MOBILITIES, SpatialMachine

REFERENCE_MACHINE_FILE = "reference_machine.toml"
SHIPPED_MACHINES = {  # names --machine takes for them
    "reference": REFERENCE_MACHINE_FILE,
    "hexapod": "reference_hexapod.toml",
    "planar-twin": "reference_planar_twin.toml",
}


def reference_machine_path() -> Path:
    """Path of the reference machine file shipped with pneuvib."""
    return shipped_machine_path("reference")


def shipped_machine_path(name: str) -> Path:
    """Path of a machine file shipped with pneuvib, by its name in ``SHIPPED_MACHINES``."""
    return Path(str(resources.files("pneuvib.machine").joinpath(SHIPPED_MACHINES[name])))


SHIPPED_FEEDS = {"gravel": "feeds/gravel.toml"}  # names a feed file takes for the shipped ones
FEED_SECTIONS = ("feed", "screen")  # the sections a feed file may hold


def feed_overrides(path: Union[str, Path]) -> dict:
    """The dotted-key overrides of a feed file: its ``[feed]`` (and ``[screen]``) sections, to set on
    a machine (``load_machine(..., overrides)``).

    Args:
        path: A TOML file, or the name of a shipped feed (``SHIPPED_FEEDS``: ``"gravel"``, a 0–10 mm
            gravel at 0.1 kg/s on a 5 mm mesh).

    Raises:
        InputError: The file cannot be read or is not valid TOML; or it holds a section other than [feed] and [screen], or no [feed].
    """
    if isinstance(path, str) and path in SHIPPED_FEEDS and not Path(path).exists():
        path = Path(str(resources.files("pneuvib.machine").joinpath(SHIPPED_FEEDS[path])))
    path = Path(path)
    data = _read_toml(path)
    extra = sorted(set(data) - set(FEED_SECTIONS))
    if extra or "feed" not in data or not all(isinstance(data[section], dict) for section in data):
        raise InputError(
            "feed", str(path), "a file of [feed] and optionally [screen] tables (or a shipped feed: " + ", ".join(SHIPPED_FEEDS) + ")"
        )
    return {f"{section}.{key}": value for section, table in data.items() for key, value in table.items()}


def load_machine(
    path: Optional[Union[str, Path]] = None,
    overrides: Union[Mapping[str, Any], Iterable[str]] = (),
) -> Machine:
    """Load and validate a machine file.

    Args:
        path: Machine TOML file, or the name of a shipped one (``SHIPPED_MACHINES``: ``"reference"``,
            ``"hexapod"``); None loads the reference machine.
        overrides: Dotted-key overrides, as a mapping or as ``"KEY=VALUE"``
            strings, e.g. ``["supports.stiffness=7e4"]``.

    Returns:
        The validated, immutable machine description (a :class:`SpatialMachine` for a file that
        says ``mobility = "spatial"``).

    Warns:
        ImplausibleValueWarning: A value that is allowed but implausible (a likely unit mistake:
            :mod:`pneuvib.machine.plausibility` lists the thresholds).

    Raises:
        InputError: The file cannot be read or is not valid TOML.
        InputError, InputError, InputError: The content
            does not describe a valid machine.
    """
    machine = machine_from_dict(machine_data(path, overrides))
    warn_implausible(machine)
    return machine


def machine_data(
    path: Optional[Union[str, Path]] = None,
    overrides: Union[Mapping[str, Any], Iterable[str]] = (),
) -> dict:
    """A machine file's plain data, shaped like the file, with dotted-key overrides applied
    (not yet validated: see :func:`machine_from_dict`).

    Raises:
        InputError: The file cannot be read or is not valid TOML.
        InputError, InputError: An override names no parameter or has a bad value.
    """
    if path is None:
        path = reference_machine_path()
    elif isinstance(path, str) and path in SHIPPED_MACHINES and not Path(path).exists():
        path = shipped_machine_path(path)  # a shipped machine by its name (a file of that name comes first)
    return apply_overrides(_read_toml(Path(path)), overrides)


def _read_toml(path: Path) -> dict:
    """A TOML file's tables.

    Raises:
        InputError: The file cannot be read or is not valid TOML.
    """
    try:
        with open(path, "rb") as stream:
            return tomllib.load(stream)
    except OSError as error:
        raise InputError.unreadable(str(path), error.strerror or str(error), "machine file") from None
    except tomllib.TOMLDecodeError as error:
        raise InputError.unreadable(str(path), f"invalid TOML: {error}", "machine file") from None


def save_machine(
    destination: Union[str, Path],
    path: Optional[Union[str, Path]] = None,
    overrides: Union[Mapping[str, Any], Iterable[str]] = (),
    header: Sequence[str] = (),
) -> Machine:
    """Write the machine file ``path`` (None: the reference machine) with ``overrides`` applied
    to ``destination``, atomically, in the same format, after checking that it is a valid machine.

    Args:
        destination: The TOML file to write; its folder must exist.
        path: The machine file it starts from.
        overrides: Dotted-key overrides, as for :func:`load_machine`.
        header: Lines written first as ``#`` comments: where the file came from.

    Returns:
        The machine the written file describes.

    Raises:
        InputError, InputError, InputError, InputError: As
            :func:`load_machine`; nothing is written then.
        OutputError: The file cannot be written.
    """
    import tomli_w  # only here: reading needs the standard library alone

    data = machine_data(path, overrides)
    machine = machine_from_dict(data)
    comments = "".join(f"# {line}\n" if line else "#\n" for text in header for line in str(text).splitlines() or [""])
    with atomic_path(destination) as temporary:
        temporary.write_text(comments + ("\n" if comments else "") + tomli_w.dumps(data), encoding="utf-8")
    return machine


def machine_from_dict(data: Mapping[str, Any]) -> Union[Machine, SpatialMachine]:
    """Build a validated :class:`Machine` from nested plain data shaped like the file; a
    :class:`SpatialMachine` when the data say ``mobility = "spatial"``.

    Raises:
        InputError: ``mobility`` is neither "planar" (the default) nor "spatial".
    """
    root = machine_class(data)
    if root is Machine and "mobility" in data:
        data = {key: value for key, value in data.items() if key != "mobility"}  # "planar", the planar machine's only one
    return schema.build(root, data)


def machine_class(data: Mapping[str, Any]) -> type:
    """:class:`Machine` or :class:`SpatialMachine`, by the data's ``mobility``.

    Raises:
        InputError: Another ``mobility``.
    """
    mobility = data.get("mobility", "planar")
    if mobility not in MOBILITIES:
        raise InputError("mobility", mobility, "one of " + ", ".join(repr(m) for m in MOBILITIES))
    return SpatialMachine if mobility == "spatial" else Machine


def apply_overrides(data: Mapping[str, Any], overrides: Union[Mapping[str, Any], Iterable[str]]) -> dict:
    """A deep copy of machine data with dotted-key overrides applied (see :func:`schema.apply_overrides`)."""
    return schema.apply_overrides(machine_class(data), data, overrides)


def parameter_unit(key: str) -> str:
    """The SI unit of a dotted machine key, e.g. ``"N/m"`` for ``supports.stiffness`` ("-" if dimensionless).

    Raises:
        InputError: The key names no parameter.
    """
    return schema.parameter_unit(Machine, key)
