"""Shared fixtures."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
# No background compiles of stored Functions while the suite runs (they would share its two cores);
# tests/test_function_store.py turns them on for its own small Functions.
os.environ.setdefault("PNEUVIB_BACKGROUND_COMPILE", "0")

from pneuvib.machine import load_machine  # noqa: E402

REPOSITORY = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def reference_machine():
    """The reference machine."""
    return load_machine()


@pytest.fixture(scope="session")
def massless_legs_machine(reference_machine):
    """The reference machine with 1e-6 kg legs, comparable with massless-leg models."""
    return reference_machine.with_overrides(["leg_masses.cylinder=1e-6", "leg_masses.piston=1e-6"])
