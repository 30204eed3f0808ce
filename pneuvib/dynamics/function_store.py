"""SX Functions kept on disk, keyed by everything they are built from.

Writing out a machine's reduced dynamics (Pinocchio's inverse dynamics as SX, the chart, their
Jacobians, the rest linearisation) costs about two seconds for a spatial machine; reading the
Functions back costs milliseconds (``casadi.Function.serialize`` and ``deserialize``).
:func:`stored` returns what ``build`` makes the first time and saves it atomically in the cache
folder (:func:`~pneuvib.compiled_function.cache_folder`), in a file named by the SHA-256 of
its key, of pneuvib's own source files and of CasADi's version: a change to the machine, to the code
that writes the expressions or to CasADi makes another file, never a stale read. A file that cannot
be read or written is rebuilt or skipped, with results unchanged. Only builds that took
``MIN_BUILD_S`` or more are kept (the rest cost less to build than to read back), of the first
``KEYS_PER_PROCESS`` keys a process builds (writing costs about as much again as building: a
process that goes through many geometries, a geometry sweep's worker or a layout search, reads what
is there but writes no more), and the folder is held under ``LIMIT_BYTES``, the least recently
written files going first. ``PNEUVIB_FUNCTION_STORE=0`` turns the store off.

Functions slow to read back (``BACKGROUND_INSTRUCTIONS`` or more: a spatial machine's collocation
Jacobians and rest linearisation) are, once written, compiled by a background process at the
lowest priority, beside their file: as :func:`~pneuvib.compiled_function.compiled` would
(``cc -O1``), and those too large for that without optimisation (``cc -O0``: 10 s for the
hexapod's collocation Jacobians, which then run 5.7 times faster than in CasADi's virtual
machine). A later process loads those libraries (a millisecond) instead of reading the Functions
back (0.3 s for the hexapod's Jacobians). The numbers are the virtual machine's to round-off.
``PNEUVIB_BACKGROUND_COMPILE=0`` turns this off.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Callable, Optional, Union

import casadi

from pneuvib.compiled_function import COMPILER_FLAGS, MAX_INSTRUCTIONS, c_code, cache_folder, compile_library

Stored = Union[casadi.Function, tuple]  # a Function, or a tuple of them
MIN_BUILD_S = 0.05  # [s] builds quicker than this are not kept
LIMIT_BYTES = 512 * 2**20  # the folder's most [bytes]
KEYS_PER_PROCESS = 2  # keys whose builds a process writes
BACKGROUND_INSTRUCTIONS = 20_000  # a stored record with a Function this large is compiled in the background
BACKGROUND_FLAGS = ("-O0", "-shared", "-fPIC")  # above MAX_INSTRUCTIONS: unoptimised, ten times quicker to compile than -O1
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
    library = _library(path)
    if library is not None:
        return library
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
        if max(function.n_instructions() for function in (built if many else (built,))) >= BACKGROUND_INSTRUCTIONS and path.is_file():
            _compile_in_background(path)
    return built


def _library(path: Path) -> Optional[Stored]:
    """The Functions of the stored file ``path`` as machine code, where a background compile left
    their libraries beside it (``<stem>.<i>of<k>.<function name>.so``, k of them: a tuple unless k
    is 0, a single Function); None where they are not all there, or one does not load."""
    found = {}
    for library in path.parent.glob(f"{path.stem}.*.so") if path.parent.is_dir() else ():
        place, name = library.name[len(path.stem) + 1 : -len(".so")].split(".", 1)
        index, count = (int(part) for part in place.split("of"))
        found[index] = (name, library)
    if not found or sorted(found) != list(range(max(count, 1))):
        return None
    try:
        functions = tuple(casadi.external(name, str(library)) for name, library in (found[i] for i in sorted(found)))
    except RuntimeError:
        return None
    return functions if count else functions[0]


def _compile_in_background(path: Path) -> None:
    """Start the compile of the stored Function ``path`` (:func:`compile_stored`) in a detached process
    of its own; nothing waits for it (``PNEUVIB_BACKGROUND_COMPILE=0``: not started)."""
    if os.environ.get("PNEUVIB_BACKGROUND_COMPILE", "1") == "0":
        return
    try:
        subprocess.Popen(
            [sys.executable, "-m", "pneuvib.dynamics.function_store", str(path)],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,  # an interrupt of this process' group does not reach it
        )
    except OSError:
        pass  # no process to start: the Function stays in the virtual machine


def compile_stored(path: Path) -> None:
    """Compile each Function stored in ``path`` into its library beside it (:func:`_library`), at the
    lowest priority (the background process :func:`stored` starts); a failure leaves that one out."""
    os.nice(19)
    record = json.loads(path.read_text(encoding="utf-8"))
    count = len(record["functions"]) if record["tuple"] else 0
    for index, text in enumerate(record["functions"]):
        function = casadi.Function.deserialize(text)
        flags = COMPILER_FLAGS if function.n_instructions() <= MAX_INSTRUCTIONS else BACKGROUND_FLAGS
        compile_library(c_code(function), path.parent / f"{path.stem}.{index}of{count}.{function.name()}.so", flags)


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
    files = sorted(
        ((entry.stat().st_mtime, entry.stat().st_size, entry) for pattern in ("*.json", "*.so") for entry in folder.glob(pattern)),
        reverse=True,
    )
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


if __name__ == "__main__":
    try:
        compile_stored(Path(sys.argv[1]))
    except (OSError, ValueError, KeyError, RuntimeError, subprocess.SubprocessError):
        sys.exit(1)
