"""Output options checked when the command line is read, before any computation.

Each is an argparse ``type``: a path that cannot be written (an unknown figure
format, a missing folder, a file where a folder is wanted, a read-only place)
ends the command at once with exit code 2, naming the option and the reason.
"""

from __future__ import annotations

import argparse
from typing import Callable, Optional, Sequence

from pneuvib.atomic_file import FIGURE_SUFFIXES, check_output_path
from pneuvib.exceptions import OutputError


def output_path(*, suffixes: Optional[Sequence[str]] = None, folder: bool = False, create_parents: bool = False) -> Callable[[str], str]:
    """An argparse type that checks an output path with :func:`~pneuvib.atomic_file.check_output_path`."""

    def checked(text: str) -> str:
        try:
            check_output_path(text, suffixes=suffixes, folder=folder, create_parents=create_parents)
        except OutputError as error:
            raise argparse.ArgumentTypeError(str(error)) from None
        return text

    checked.__name__ = "folder" if folder else "output file"  # argparse names the type in its messages
    return checked


FIGURE_FILE = output_path(suffixes=FIGURE_SUFFIXES)
