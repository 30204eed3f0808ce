"""The store of SX Functions on disk: what it reads back computes what was built, another key or
another source builds anew, a damaged file is rebuilt, and the store can be turned off."""

from __future__ import annotations

import casadi
import numpy as np
import pytest

from pneuvib.dynamics import function_store


@pytest.fixture
def store(tmp_path, monkeypatch):
    monkeypatch.setenv("PNEUVIB_CACHE", str(tmp_path))
    monkeypatch.setattr(function_store, "MIN_BUILD_S", 0.0)
    monkeypatch.setattr(function_store, "KEYS_PER_PROCESS", 100)
    monkeypatch.setattr(function_store, "_WRITTEN", set())
    return tmp_path / "functions"


def builder(calls, scale=2.0):
    def build():
        calls.append(1)
        x = casadi.SX.sym("x", 3)
        return casadi.Function("f", [x], [scale * casadi.sin(x), casadi.jacobian(casadi.sin(x), x)]), casadi.Function("g", [x], [x])

    return build


def test_what_is_read_back_computes_what_was_built(store):
    calls = []
    first = function_store.stored("pair", "machine A", builder(calls))
    again = function_store.stored("pair", "machine A", builder(calls))
    assert len(calls) == 1 and isinstance(again, tuple) and len(list(store.iterdir())) == 1
    point = np.array([0.1, -0.4, 2.0])
    for built, read in zip(first, again):
        for a, b in zip(built.call([point]), read.call([point])):
            assert np.array_equal(np.asarray(a), np.asarray(b))
    function_store.stored("pair", "machine B", builder(calls, scale=3.0))
    assert len(calls) == 2 and len(list(store.iterdir())) == 2


def test_another_source_a_damaged_file_and_the_switch(store, monkeypatch):
    calls = []
    function_store.stored("pair", "machine A", builder(calls))
    (path,) = store.iterdir()
    path.write_text("{not json")
    function_store.stored("pair", "machine A", builder(calls))
    assert len(calls) == 2 and path.read_text().startswith("{")
    monkeypatch.setattr(function_store, "source_digest", lambda: "edited")
    function_store.stored("pair", "machine A", builder(calls))
    assert len(calls) == 3 and len(list(store.iterdir())) == 2
    monkeypatch.setenv("PNEUVIB_FUNCTION_STORE", "0")
    function_store.stored("pair", "machine A", builder(calls))
    assert len(calls) == 4


def test_the_folder_stays_under_its_limit(store, monkeypatch):
    calls = []
    function_store.stored("pair", "key 0", builder(calls))
    size = next(store.iterdir()).stat().st_size
    monkeypatch.setattr(function_store, "LIMIT_BYTES", int(2.5 * size))
    for key in range(1, 5):
        function_store.stored("pair", f"key {key}", builder(calls))
    assert len(list(store.iterdir())) == 2


def test_a_process_writes_its_first_keys_only(store, monkeypatch):
    """A process that goes through many geometries reads what is stored but writes no more."""
    monkeypatch.setattr(function_store, "KEYS_PER_PROCESS", 2)
    calls = []
    for key in ("a", "b", "c", "a"):
        function_store.stored("pair", key, builder(calls))
    assert len(calls) == 3 and len(list(store.iterdir())) == 2


def test_large_functions_are_compiled_in_the_background(store, monkeypatch):
    """With the threshold at 0, writing a record starts a background compile of each of its Functions;
    a later read loads the libraries (machine code, no virtual machine) and they compute what was
    built, bit for bit; with the switch off, none is started."""
    import time

    monkeypatch.setenv("PNEUVIB_BACKGROUND_COMPILE", "1")
    monkeypatch.setattr(function_store, "BACKGROUND_INSTRUCTIONS", 0)
    calls = []
    built = function_store.stored("pair", "compiled", builder(calls))
    deadline = time.monotonic() + 120
    while len(list(store.glob("*.so"))) < 2 and time.monotonic() < deadline:
        time.sleep(0.2)
    libraries = sorted(path.name for path in store.glob("*.so"))
    assert len(libraries) == 2 and libraries[0].endswith(".0of2.f.so") and libraries[1].endswith(".1of2.g.so")
    loaded = function_store.stored("pair", "compiled", builder(calls))
    assert len(calls) == 1 and all(function.class_name() == "External" for function in loaded)
    point = np.array([0.1, -0.4, 2.0])
    for a_function, b_function in zip(built, loaded):
        for a, b in zip(a_function.call([point]), b_function.call([point])):
            assert np.array_equal(np.asarray(a), np.asarray(b))
    monkeypatch.setenv("PNEUVIB_BACKGROUND_COMPILE", "0")
    function_store.stored("pair", "not compiled", builder(calls))
    time.sleep(1.0)
    assert len(list(store.glob("*.so"))) == 2
