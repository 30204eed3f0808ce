"""SX Functions kept on disk, keyed by everything they are built from.

Writing out a machine's reduced dynamics (Pinocchio's inverse dynamics as SX, the chart, their
Jacobians, the rest linearisation) costs about two seconds for a spatial machine; reading the
Functions back costs milliseconds (``casadi.Function.serialize`` and ``deserialize``).
:func:`stored` returns what ``build`` makes the first time and saves it atomically in the cache
folder (:func:`~pneuvib.dynamics.compiled_function.cache_folder`), in a file named by the SHA-256 of
its key, of pneuvib's own source files and of CasADi's version: a change to the machine, to the code
that writes the expressions or to CasADi makes another file, never a stale read. A file that cannot
be read or written is rebuilt or skipped, with results unchanged. Only builds that took
``MIN_BUILD_S`` or more are kept (the rest cost less to build than to read back), of the first
``KEYS_PER_PROCESS`` keys a process builds (writing costs about as much again as building: a
process that goes through many geometries, a geometry sweep's worker or a layout search, reads what
is there but writes no more), and the folder is held under ``LIMIT_BYTES``, the least recently
written files going first. ``PNEUVIB_FUNCTION_STORE=0`` turns the store off.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import tempfile
import time
from pathlib import Path
from typing import Callable, Union

import casadi

from pneuvib.dynamics.compiled_function import cache_folder

Stored = Union[casadi.Function, tuple]  # a Function, or a tuple of them
MIN_BUILD_S = 0.05  # [s] builds quicker than this are not kept
LIMIT_BYTES = 512 * 2**20  # the folder's most [bytes]
KEYS_PER_PROCESS = 2  # keys whose builds a process writes
_WRITTEN: set = set()  # the keys this process has written


def stored(name: str, key: str, build: Callable[[], Stored]) -> Stored:
    """The Function (or tuple of Functions) ``build`` makes for ``key``, from the store when it holds it.

    Args:
        name: What it is, for the file's name (e.g. ``"rest"``).
        key: Everything the Functions depend on besides pneuvib's code, as text (e.g. the machine's
            values as JSON).
        build: Makes them.
    """
    if os.environ.get("PNEUVIB_FUNCTION_STORE", "1") == "0":
        return build()
    digest = hashlib.sha256("\n".join((name, key, source_digest(), casadi.__version__)).encode()).hexdigest()[:24]
    path = cache_folder() / "functions" / f"{name}-{digest}.json"
    try:
        texts = json.loads(path.read_text(encoding="utf-8"))
        functions = tuple(casadi.Function.deserialize(text) for text in texts["functions"])
        return functions if texts["tuple"] else functions[0]
    except (OSError, ValueError, KeyError, RuntimeError):
        pass  # not stored yet, or unreadable: build it
    start = time.perf_counter()
    built = build()
    if time.perf_counter() - start >= MIN_BUILD_S and (key in _WRITTEN or len(_WRITTEN) < KEYS_PER_PROCESS):
        _WRITTEN.add(key)
        many = isinstance(built, tuple)
        _write(path, {"tuple": many, "functions": [function.serialize() for function in (built if many else (built,))]})
    return built


def _write(path: Path, data: dict) -> None:
    """Write ``data`` as JSON atomically (a concurrent process may write the same); skip if the folder is not writable."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile("w", dir=path.parent, suffix=".tmp", delete=False, encoding="utf-8") as file:
            json.dump(data, file)
        os.replace(file.name, path)
        _trim(path.parent)
    except OSError:
        pass


def _trim(folder: Path) -> None:
    """Delete the least recently written files until the folder holds at most ``LIMIT_BYTES``."""
    files = sorted(((entry.stat().st_mtime, entry.stat().st_size, entry) for entry in folder.glob("*.json")), reverse=True)
    total = 0
    for _, size, entry in files:
        total += size
        if total > LIMIT_BYTES:
            entry.unlink(missing_ok=True)


@functools.lru_cache(maxsize=1)
def source_digest() -> str:
    """The SHA-256 of every Python file of the pneuvib package, by path and content."""
    digest = hashlib.sha256()
    root = Path(__file__).resolve().parent.parent
    for path in sorted(root.rglob("*.py")):
        digest.update(str(path.relative_to(root)).encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()
