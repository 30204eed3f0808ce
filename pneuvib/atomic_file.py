"""Atomic writing of result files: write beside the target, then rename."""

from __future__ import annotations

import contextlib
import os
from pathlib import Path
from typing import Iterator, Union

from pneuvib.exceptions import OutputError


@contextlib.contextmanager
def atomic_path(path: Union[str, Path]) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success it replaces ``path``.

    The temporary name keeps the suffix, so writers that pick a format from it
    (matplotlib) still do. Readers never see a half-written file.

    Raises:
        OutputError: The folder does not exist or the file cannot be written.
    """
    path = Path(path)
    if not path.parent.is_dir():
        raise OutputError(str(path), f"folder '{path.parent}' does not exist")
    temporary = path.with_name(f".{path.stem}.{os.getpid()}.tmp{path.suffix}")
    try:
        yield temporary
        temporary.replace(path)
    except OSError as error:
        raise OutputError(str(path), error.strerror or str(error)) from None
    finally:
        temporary.unlink(missing_ok=True)
