"""The ``a=…,b=…,alpha=…`` option shared by commands that take an ellipse."""

from __future__ import annotations

import math

from pneuvib.exceptions import InputError
from pneuvib.machine.parameters import Machine


def parse_ellipse_option(text: str, option: str, machine: Machine, *, free_alpha: bool = False) -> dict:
    """``a=<m>,b=<m>,alpha=<deg>`` → {"a" [m], "b" [m], "alpha" [rad] or None}.

    Missing items default to the machine's ``[kinematics]`` path (a = x_a,
    b = z_a, alpha = 0); a machine without one needs a and b. With ``free_alpha``, ``alpha=free`` leaves the
    inclination open (None).

    Raises:
        InputError: An item is not one of a, b, alpha, or not a number.
    """
    path = machine.kinematics
    values = {"a": None if path is None else path.semi_axis_x, "b": None if path is None else path.semi_axis_z, "alpha": 0.0}
    allowed = "items a=<m>, b=<m>, alpha=<deg>" + ("|free" if free_alpha else "")
    for item in filter(None, (text or "").split(",")):
        key, sep, raw = item.partition("=")
        key, raw = key.strip(), raw.strip()
        if not sep or key not in values:
            raise InputError(option, item, allowed)
        if key == "alpha" and free_alpha and raw == "free":
            values["alpha"] = None
            continue
        try:
            number = float(raw)
        except ValueError:
            prefix = "ellipse" if option == "--ellipse" else "target"
            raise InputError(f"{prefix}.{key}", raw, "a number") from None
        values[key] = math.radians(number) if key == "alpha" else number
    if values["a"] is None or values["b"] is None:
        raise InputError(option, text or "(not given)", "a=<m>,b=<m>[,alpha=<deg>]: this machine has no [kinematics] path to default to")
    return values
