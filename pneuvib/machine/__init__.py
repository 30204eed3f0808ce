"""Machine description: typed parameters and the machine TOML files that hold them."""

from pneuvib.machine.machine_file import (
    apply_overrides,
    load_machine,
    machine_data,
    machine_from_dict,
    reference_machine_path,
    save_machine,
)
from pneuvib.machine.schema import parse_override
from pneuvib.machine.parameters import (
    Deck,
    Material,
    Screen,
    Drive,
    Geometry,
    Kinematics,
    Leg,
    LegMasses,
    Machine,
    PaperResults,
    Plate,
    Platform,
    Pneumatics,
    StrokeLimits,
    Supports,
)

__all__ = [
    "Deck",
    "Material",
    "Screen",
    "Drive",
    "Geometry",
    "Kinematics",
    "Leg",
    "LegMasses",
    "Machine",
    "PaperResults",
    "Plate",
    "Platform",
    "Pneumatics",
    "StrokeLimits",
    "Supports",
    "apply_overrides",
    "load_machine",
    "machine_data",
    "machine_from_dict",
    "parse_override",
    "reference_machine_path",
    "save_machine",
]
