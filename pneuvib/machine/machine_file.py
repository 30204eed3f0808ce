"""Reading machine TOML files into validated :class:`Machine` objects.

A machine file has one table per section of :class:`Machine` and one
``[[legs]]`` entry per leg; ``reference_machine.toml`` beside this module is
the reference machine and the default everywhere. Any value can be overridden
with a dotted key: ``supports.stiffness=7e4``, ``leg_masses.piston=1e-6`` or,
for one leg, ``legs.leg1.bore=0.03``.
"""

from __future__ import annotations

import tomllib
from collections.abc import Iterable, Mapping
from importlib import resources
from pathlib import Path
from typing import Any, Optional, Union

from pneuvib.exceptions import MachineFileError
from pneuvib.machine import schema
from pneuvib.machine.parameters import Machine

REFERENCE_MACHINE_FILE = "reference_machine.toml"


def reference_machine_path() -> Path:
    """Path of the reference machine file shipped with pneuvib."""
    return Path(str(resources.files("pneuvib.machine").joinpath(REFERENCE_MACHINE_FILE)))


def load_machine(
    path: Optional[Union[str, Path]] = None,
    overrides: Union[Mapping[str, Any], Iterable[str]] = (),
) -> Machine:
    """Load and validate a machine file.

    Args:
        path: Machine TOML file; None loads the reference machine.
        overrides: Dotted-key overrides, as a mapping or as ``"KEY=VALUE"``
            strings, e.g. ``["supports.stiffness=7e4"]``.

    Returns:
        The validated, immutable machine description.

    Raises:
        MachineFileError: The file cannot be read or is not valid TOML.
        MissingKeyError, UnknownKeyError, InvalidParameterError: The content
            does not describe a valid machine.
    """
    path = Path(path) if path is not None else reference_machine_path()
    try:
        with open(path, "rb") as stream:
            data = tomllib.load(stream)
    except OSError as error:
        raise MachineFileError(str(path), error.strerror or str(error)) from None
    except tomllib.TOMLDecodeError as error:
        raise MachineFileError(str(path), f"invalid TOML: {error}") from None
    return machine_from_dict(apply_overrides(data, overrides))


def machine_from_dict(data: Mapping[str, Any]) -> Machine:
    """Build a validated :class:`Machine` from nested plain data shaped like the file."""
    return schema.build(Machine, data)


def apply_overrides(data: Mapping[str, Any], overrides: Union[Mapping[str, Any], Iterable[str]]) -> dict:
    """A deep copy of machine data with dotted-key overrides applied (see :func:`schema.apply_overrides`)."""
    return schema.apply_overrides(Machine, data, overrides)


def parameter_unit(key: str) -> str:
    """The SI unit of a dotted machine key, e.g. ``"N/m"`` for ``supports.stiffness`` ("-" if dimensionless).

    Raises:
        UnknownKeyError: The key names no parameter.
    """
    return schema.parameter_unit(Machine, key)
