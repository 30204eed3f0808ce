"""Atomic writing of result files: write beside the target, then rename."""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path
from typing import Iterator, Optional, Sequence, Union

from pneuvib.exceptions import OutputError
from pneuvib.interruption import raise_if_interrupted

# The figure formats of matplotlib's default backend that the plots are written in.
FIGURE_SUFFIXES = (".png", ".pdf", ".svg", ".jpg", ".jpeg", ".tif", ".tiff", ".eps", ".ps")


def check_output_path(
    path: Union[str, Path], *, suffixes: Optional[Sequence[str]] = None, folder: bool = False, create_parents: bool = False
) -> Path:
    """Check, before any work, that a result can be written at ``path``.

    Args:
        path: The file (or, with ``folder``, the folder) to be written.
        suffixes: The allowed endings (e.g. :data:`FIGURE_SUFFIXES`), or None for any.
        folder: ``path`` is a folder to write into, created if missing.
        create_parents: Missing parent folders will be created.

    Returns:
        The path.

    Raises:
        OutputError: The ending is not allowed, ``path`` is of the wrong kind (a folder for a
            file, a file for a folder), its folder is missing or not a folder, or nothing can be
            written there.
    """
    path = Path(path)
    if suffixes is not None and path.suffix.lower() not in suffixes:
        raise OutputError(str(path), f"its ending {path.suffix or '(none)'!r} is not one of {', '.join(suffixes)}")
    if folder and path.exists() and not path.is_dir():
        raise OutputError(str(path), "exists and is not a folder")
    if not folder and path.is_dir():
        raise OutputError(str(path), "is a folder, not a file")
    parent = path if folder else path.parent
    if create_parents or folder:
        while not parent.exists() and parent != parent.parent:
            parent = parent.parent
    if not parent.exists():
        raise OutputError(str(path), f"folder '{parent}' does not exist")
    if not parent.is_dir():
        raise OutputError(str(path), f"'{parent}' is not a folder")
    try:
        with tempfile.NamedTemporaryFile(dir=parent, prefix=".pneuvib-check-"):
            pass
    except OSError as error:
        raise OutputError(str(path), f"folder '{parent}' cannot be written ({error.strerror or error})") from None
    return path


@contextlib.contextmanager
def atomic_path(path: Union[str, Path], *, marked_partial: bool = False) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success it replaces ``path``.

    The temporary name keeps the suffix, so writers that pick a format from it
    (matplotlib) still do. Readers never see a half-written file, and a run that
    was interrupted (:mod:`pneuvib.interruption`) renames nothing into place, unless the
    file is ``marked_partial``: a record of the work an interrupted run finished, that says so.

    Raises:
        OutputError: The folder does not exist or the file cannot be written.
        Interrupted: A signal arrived before the file was complete.
    """
    path = Path(path)
    if not path.parent.is_dir():
        raise OutputError(str(path), f"folder '{path.parent}' does not exist")
    temporary = path.with_name(f".{path.stem}.{os.getpid()}.tmp{path.suffix}")
    try:
        yield temporary
        if not marked_partial:
            raise_if_interrupted()
        temporary.replace(path)
    except OSError as error:
        raise OutputError(str(path), error.strerror or str(error)) from None
    finally:
        temporary.unlink(missing_ok=True)
