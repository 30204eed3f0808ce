"""CasADi Functions compiled to machine code by the system's C compiler, cached on disk.

CasADi evaluates an SX Function in its virtual machine, about 3 ns an
instruction; compiled C is about 15 times faster. :func:`compiled` writes the
Function's C (CasADi's code generator), compiles it once with ``cc -O1``
into the cache folder, named by the hash of that C, and loads it with
``casadi.external``; a later process, or another worker of a sweep, loads
the same library without compiling. The numbers are the same as the virtual
machine's to round-off. Without a C compiler (or if it fails) the Function
is returned as it is, with a warning, once: results are unchanged, only
slower.

The cache folder is ``$PNEUVIB_CACHE``, else ``$XDG_CACHE_HOME/pneuvib``,
else ``~/.cache/pneuvib``; the C compiler is ``$CC``, else ``cc``.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
import warnings
from pathlib import Path

import casadi
import numpy as np

COMPILER_FLAGS = ("-O1", "-shared", "-fPIC")  # -O2 compiles slower and ran no faster on these Functions
MAX_INSTRUCTIONS = 60_000  # compiled below this (the planar collocation's Jacobians, 8 699: 1 s; the hexapod's rest
# linearisation, 49 633: 10 s); above it the virtual machine (the hexapod's collocation Jacobians, 153 683: 114 s to compile)
_WARNED: list = []


def cache_folder() -> Path:
    """Where compiled Functions are kept (see the module's notes)."""
    if os.environ.get("PNEUVIB_CACHE"):
        return Path(os.environ["PNEUVIB_CACHE"])
    base = Path(os.environ["XDG_CACHE_HOME"]) if os.environ.get("XDG_CACHE_HOME") else Path.home() / ".cache"
    return base / "pneuvib"


def compiled(function: casadi.Function) -> casadi.Function:
    """``function`` compiled and loaded (the same inputs, outputs and name), or ``function`` itself
    when it cannot be compiled here or is too large to compile quickly (``MAX_INSTRUCTIONS``)."""
    if function.class_name() == "External" or function.n_instructions() > MAX_INSTRUCTIONS:
        return function  # machine code already (a library the Function store loaded), or too large
    code = c_code(function)
    digest = hashlib.sha256(code.encode()).hexdigest()[:20]
    library = cache_folder() / f"{function.name()}-{digest}.so"
    if not library.is_file():
        try:
            compile_library(code, library)
        except (OSError, subprocess.SubprocessError) as error:
            if not _WARNED:
                _WARNED.append(True)
                warnings.warn(f"pneuvib: CasADi Functions run uncompiled (slower, same results): {error}", RuntimeWarning, stacklevel=2)
            return function
    return casadi.external(function.name(), str(library))


def c_code(function: casadi.Function) -> str:
    """``function``'s C, by CasADi's code generator (no header)."""
    generator = casadi.CodeGenerator(f"{function.name()}_code", {"with_header": False})
    generator.add(function)
    return generator.dump()


def compile_library(code: str, library: Path, flags: tuple = COMPILER_FLAGS) -> None:
    """Compile C ``code`` into ``library`` with ``flags``, atomically (a concurrent process may do the same).

    Raises:
        OSError: No C compiler.
        subprocess.SubprocessError: It failed.
    """
    compiler = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if compiler is None:
        raise OSError("no C compiler (set CC, or install gcc)")
    library.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=library.parent) as folder:
        source, output = Path(folder) / "function.c", Path(folder) / library.name
        source.write_text(code, encoding="utf-8")
        completed = subprocess.run([compiler, *flags, "-o", str(output), str(source), "-lm"], capture_output=True, text=True, timeout=600)
        if completed.returncode != 0:
            raise subprocess.SubprocessError(f"{compiler} failed: {completed.stderr.strip()[:500]}")
        os.replace(output, library)


class MappedBuffers:
    """``function`` mapped over ``rows`` rows and called into numpy arrays, which are its memory.

    A mapped input is an array (rows, its size) (C order: CasADi's size × rows), an input in
    ``shared`` an array of its size that every row takes; an output is (rows, its size) for a
    column vector, else (rows, columns, rows of the matrix) (each row's matrix column-major). Set
    the inputs, ``call()``, read the outputs: they are overwritten by the next call. Keep one per
    thread (CasADi's buffer is the call's memory).

    Attributes:
        inputs: The input arrays, in the Function's order.
        outputs: The output arrays, in the Function's order.
    """

    def __init__(self, function: casadi.Function, rows: int, shared: tuple = ()):
        # map(rows) where no input is shared: CasADi's virtual machine runs it as one SX, the general form call by call
        mapped = function.map(f"{function.name()}_map", "serial", rows, list(shared), []) if shared else function.map(rows)
        self._buffer, self.call = mapped.buffer()
        self.inputs = [np.zeros(function.numel_in(i) if i in shared else (rows, function.numel_in(i))) for i in range(function.n_in())]
        self.outputs = [
            np.zeros((rows, function.size1_out(i)) if function.size2_out(i) == 1 else (rows, function.size2_out(i), function.size1_out(i)))
            for i in range(function.n_out())
        ]
        for index, array in enumerate(self.inputs):
            self._buffer.set_arg(index, memoryview(array))
        for index, array in enumerate(self.outputs):
            self._buffer.set_res(index, memoryview(array))
