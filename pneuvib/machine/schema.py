"""Validated building of frozen parameter dataclasses from nested plain data, and dotted-key overrides.

Generic over the root dataclass (for pneuvib, :class:`~pneuvib.machine.Machine`):
each field declares its unit and allowed values through
:func:`pneuvib.machine.parameters.parameter`; a field typed ``tuple[Item, ...]``
is an array of tables whose items are addressed by their ``name``
(``legs.leg1.bore``). This module imports no parameter class, so the classes
may use it (``Machine.with_overrides``) without an import cycle.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import math
import tomllib
import typing
from collections.abc import Iterable, Mapping
from typing import Any, Optional, Union

from pneuvib.exceptions import InputError


@functools.cache  # type hints of the parameter classes: resolving them dominates loading a machine
def field_types(cls) -> dict[str, Any]:
    """Field name → resolved type of a dataclass."""
    hints = typing.get_type_hints(cls)
    return {f.name: hints[f.name] for f in dataclasses.fields(cls)}


@functools.cache
def _fields(cls) -> tuple:
    return dataclasses.fields(cls)


def build(cls, table: Any, prefix: str = ""):
    """Instantiate dataclass ``cls`` from ``table``, validating every key.

    Raises:
        InputError, InputError, InputError: naming the dotted key.
    """
    if not isinstance(table, Mapping):
        raise InputError(prefix.rstrip(".") or "machine", table, "a table")
    types = field_types(cls)
    unknown = set(table) - set(types)
    if unknown:
        raise InputError.unknown(prefix + sorted(map(str, unknown))[0], [prefix + name for name in types])
    values = {}
    for field in _fields(cls):
        key = prefix + field.name
        if field.name not in table:
            if field.default is dataclasses.MISSING:
                raise InputError.missing(key)
            continue
        values[field.name] = _convert(types[field.name], table[field.name], key, field)
    return cls(**values)


def plain_data(instance) -> dict:
    """A parameter dataclass as nested plain data shaped like its TOML file: tables as dicts, arrays
    (of tables or numbers) as lists, unset optional values (None) and empty lists of names left out."""

    def plain(value):
        if isinstance(value, dict):
            return {key: plain(item) for key, item in value.items() if item is not None and item != ()}
        if isinstance(value, (list, tuple)):
            return [plain(item) for item in value]
        return value

    return plain(dataclasses.asdict(instance))


def parse_override(text: str) -> tuple[str, Any]:
    """Split ``"KEY=VALUE"``; VALUE is read as a TOML value, else as a bare string.

    Raises:
        InputError: There is no ``=`` or no key (key ``override``).
    """
    key, sep, raw = text.partition("=")
    key, raw = key.strip(), raw.strip()
    if not sep or not key or not raw:
        raise InputError("override", text, "KEY=VALUE (e.g. supports.stiffness=7e4)")
    try:
        value = tomllib.loads(f"value = {raw}")["value"]
    except tomllib.TOMLDecodeError:
        value = raw
    return key, value


def apply_overrides(root, data: Mapping[str, Any], overrides: Union[Mapping[str, Any], Iterable[str]]) -> dict:
    """A deep copy of ``data`` with dotted-key overrides applied, the keys checked against ``root``'s
    schema: an override may set an optional key that the data leaves out, but not invent one. A
    3-vector's component is set by its key with ``_x``, ``_y`` or ``_z`` (``legs.leg1.base_y``)
    where the schema has no such key itself.

    Raises:
        InputError: A key names no parameter (the error lists the valid ones); or a string override is not ``KEY=VALUE``.
    """
    result = _copy(dict(data))
    items = overrides.items() if isinstance(overrides, Mapping) else map(parse_override, overrides)
    for key, value in items:
        component = _vector_component(root, key)
        if component is None:
            table, name = _locate(root, result, key)
            table[name] = value
        else:
            try:
                table, name = _locate(root, result, component[0])
            except InputError as error:  # an unknown item: named by the key as given
                if error.case != "unknown":
                    raise
                raise InputError.unknown(key, error.valid_keys) from None
            vector = list(table[name])
            vector[component[1]] = value
            table[name] = vector
    return result


def _vector_component(root, key: str) -> Optional[tuple[str, int]]:
    """(the 3-vector's key, the component's index) for a key that ends in ``_x``, ``_y`` or ``_z``
    and names no parameter itself, where its stem names a 3-vector; else None."""
    stem, sep, axis = key.rpartition("_")
    if not sep or axis not in ("x", "y", "z"):
        return None
    try:
        _field_of(root, key, None)
        return None  # a parameter of its own (a planar leg's base_x)
    except InputError:
        pass
    try:
        cls, name = _field_of(root, stem, None)
    except InputError:
        return None
    if typing.get_args(field_types(cls)[name]) != (float, float, float):
        return None
    return stem, "xyz".index(axis)


def _copy(data):
    """A deep copy of plain data (tables, arrays and immutable values), faster than ``copy.deepcopy``;
    any other object is deep-copied."""
    if isinstance(data, dict):
        return {key: _copy(value) for key, value in data.items()}
    if isinstance(data, list):
        return [_copy(value) for value in data]
    if isinstance(data, (str, int, float, bool, type(None))):
        return data
    return copy.deepcopy(data)


def parameter_unit(root, key: str) -> str:
    """The SI unit of a dotted key, e.g. ``"N/m"`` ("-" if dimensionless).

    Raises:
        InputError: The key names no parameter.
    """
    cls, name = _field_of(root, key, None)
    field = next(f for f in dataclasses.fields(cls) if f.name == name)
    return field.metadata.get("unit") or "-"


@functools.cache
def _optional_inner(field_type):
    """X of Optional[X], else the type itself."""
    if typing.get_origin(field_type) is Union:
        return next(t for t in typing.get_args(field_type) if t is not type(None))
    return field_type


@functools.cache
def _item_type(field_type):
    """The item dataclass of a ``tuple[Item, ...]`` field, else None."""
    if typing.get_origin(field_type) is tuple and dataclasses.is_dataclass(typing.get_args(field_type)[0]):
        return typing.get_args(field_type)[0]
    return None


@functools.cache
def _vector_size(field_type) -> Optional[int]:
    """n for a ``tuple[float, ..., float]`` (n floats) field, a vector such as a 3-D point; else None."""
    arguments = typing.get_args(field_type)
    if typing.get_origin(field_type) is tuple and arguments and all(a is float for a in arguments):
        return len(arguments)
    return None


def _field_of(root, key: str, data):
    """(dataclass, field name) that ``key`` names; with ``data``, named items must exist in it."""
    parts = key.split(".")
    sections = field_types(root)
    if parts[0] not in sections:
        raise InputError.unknown(key, sections)
    section_type = _optional_inner(sections[parts[0]])
    if len(parts) == 1 and not dataclasses.is_dataclass(section_type) and _item_type(section_type) is None:
        return root, parts[0]  # a value at the file's top, such as held
    item = _item_type(section_type)
    if item is not None:
        names = [entry.get("name") for entry in (data or {}).get(parts[0], [])] if data is not None else None
        if len(parts) != 3 or (names is not None and parts[1] not in names):
            raise InputError.unknown(key, [f"{parts[0]}.{name}.<field>" for name in (names or ["<name>"])])
        cls, name = item, parts[2]
    elif dataclasses.is_dataclass(section_type):
        if len(parts) != 2:
            raise InputError.unknown(key, [f"{parts[0]}.{f}" for f in field_types(section_type)])
        cls, name = section_type, parts[1]
    else:
        raise InputError.unknown(key, sections)
    if name not in field_types(cls):
        raise InputError.unknown(key, [f"{'.'.join(parts[:-1])}.{f}" for f in field_types(cls)])
    return cls, name


def _locate(root, data: dict, key: str) -> tuple[dict, str]:
    """The table in ``data`` that holds ``key``'s value, and the value's name there."""
    _field_of(root, key, data)
    parts = key.split(".")
    if len(parts) == 1:
        return data, key
    if _item_type(field_types(root)[parts[0]]) is not None:
        entries = data.get(parts[0], [])
        return entries[[entry.get("name") for entry in entries].index(parts[1])], parts[2]
    return data.setdefault(parts[0], {}), parts[1]


def _convert(field_type, value: Any, key: str, field: dataclasses.Field):
    if dataclasses.is_dataclass(field_type):
        return build(field_type, value, key + ".")
    item_type = _item_type(field_type)
    if item_type is not None:
        if not isinstance(value, list) or not value:
            raise InputError(key, value, "a non-empty array of tables")
        items = []
        for index, item in enumerate(value):
            name = item.get("name", index) if isinstance(item, Mapping) else index
            items.append(build(item_type, item, f"{key}.{name}."))
        return tuple(items)
    if typing.get_origin(field_type) is Union:  # Optional[X]
        field_type = _optional_inner(field_type)
        if dataclasses.is_dataclass(field_type):
            return build(field_type, value, key + ".")
    value = _check_type(field_type, value, key)
    rule = field.metadata.get("rule")
    if rule is not None and not rule.test(value):
        unit = field.metadata.get("unit")
        allowed = rule.description + (f" [{unit}]" if unit and unit != "-" else "")
        raise InputError(key, list(value) if isinstance(value, tuple) else value, allowed)
    return value


@functools.cache
def _is_series(field_type) -> bool:
    """A ``tuple[float, ...]`` field: a series of numbers of any length, such as sieve sizes."""
    return typing.get_origin(field_type) is tuple and typing.get_args(field_type) == (float, Ellipsis)


@functools.cache
def _is_names(field_type) -> bool:
    """A ``tuple[str, ...]`` field: a list of names, such as held coordinates."""
    return typing.get_origin(field_type) is tuple and typing.get_args(field_type) == (str, Ellipsis)


def _check_type(field_type, value: Any, key: str):
    if _is_names(field_type):
        if not (isinstance(value, (list, tuple)) and all(isinstance(v, str) for v in value) and len(set(value)) == len(value)):
            raise InputError(key, value, 'an array of distinct names, e.g. ["y", "rx", "rz"]')
        return tuple(value)
    if _is_series(field_type):
        if not (
            isinstance(value, (list, tuple))
            and len(value) >= 2
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value)
        ):
            raise InputError(key, value, "an array of at least 2 finite numbers, e.g. [0.0, 0.005, 0.01]")
        return tuple(float(v) for v in value)
    size = _vector_size(field_type)
    if size is not None:
        if not (
            isinstance(value, (list, tuple))
            and len(value) == size
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value)
        ):
            raise InputError(key, value, f"an array of {size} finite numbers, e.g. [0.1, -0.2, 0.0]")
        return tuple(float(v) for v in value)
    if field_type is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InputError(key, value, "a number")
        return float(value)
    if field_type is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise InputError(key, value, "an integer")
        return value
    if field_type is str:
        if not isinstance(value, str) or not value:
            raise InputError(key, value, "a non-empty string")
        return value
    raise TypeError(f"unsupported parameter type {field_type!r} for {key}")


@dataclasses.dataclass(frozen=True)
class KeyDescription:
    """One machine-file key, as the schema declares it (the machine-file reference is generated from these).

    Attributes:
        key: Dotted key, items of an array of tables as ``<name>`` (``legs.<name>.bore``).
        unit: SI unit ("-" dimensionless, "" text).
        default: The default, or None for a required key (``"none"`` where it defaults to unset).
        required: Whether the file must give it (within its table, where the table is present).
        allowed: What the rule allows ("any" where there is no rule).
        meaning: The field's line in its class's ``Attributes:`` docstring.
    """

    key: str
    unit: str
    default: Any
    required: bool
    allowed: str
    meaning: str


def describe(root) -> list[KeyDescription]:
    """Every key of the root dataclass ``root``, in declaration order."""
    return list(_describe(root, ""))


def _describe(cls, prefix: str):
    meanings = _attribute_docs(cls)
    for field in _fields(cls):
        field_type = _optional_inner(field_types(cls)[field.name])
        key = prefix + field.name
        item = _item_type(field_type)
        if item is not None:
            yield from _describe(item, f"{key}.<name>.")
        elif dataclasses.is_dataclass(field_type):
            yield from _describe(field_type, key + ".")
        else:
            rule = field.metadata.get("rule")
            has_default = field.default is not dataclasses.MISSING
            default = ("none" if field.default is None else field.default) if has_default else None
            yield KeyDescription(
                key,
                field.metadata.get("unit", ""),
                default,
                not has_default,
                rule.description if rule is not None else "any",
                meanings.get(field.name, ""),
            )


@functools.cache
def _attribute_docs(cls) -> dict[str, str]:
    """Field name → its description in the ``Attributes:`` sections of ``cls``'s docstring and its bases'
    (a subclass's own words win), continuation lines joined."""
    found: dict[str, str] = {}
    for klass in reversed(cls.__mro__):
        lines = (klass.__doc__ or "").splitlines()
        try:
            start = next(i for i, line in enumerate(lines) if line.strip() == "Attributes:")
        except StopIteration:
            continue
        indent, names = None, []
        for line in lines[start + 1 :]:
            if not line.strip():
                break
            depth = len(line) - len(line.lstrip())
            indent = depth if indent is None else indent
            if depth < indent:
                break
            text = line.strip()
            if depth == indent and ":" in text:
                names, _, rest = text.partition(":")
                names = [each.strip() for each in names.split(",")]  # "a, b: text" describes both
                for each in names:
                    found[each] = rest.strip()
            elif names:
                for each in names:
                    found[each] = f"{found[each]} {text}"
    return found
