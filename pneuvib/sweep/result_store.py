"""A sweep's results as a Parquet dataset written part by part, so a sweep can resume.

The output path is a folder of ``part-*.parquet`` files (pandas and pyarrow
read it as one table) and a manifest, ``_sweep.json``, that records the
sweep's definition: the base machine, the swept keys, the method and its
options, and the sampling of every run that added designs (pyarrow skips
names that start with ``_``). Each row carries its ``design_key``, so a run
evaluates only the designs the dataset does not hold yet; a run whose
definition does not fit the manifest is refused before anything is written.
Each part is written beside its final name and renamed into place, so a
killed sweep leaves only whole parts.
"""

from __future__ import annotations

import json
import os
import uuid
from pathlib import Path
from typing import Optional, Union

from pneuvib.atomic_file import atomic_path
from pneuvib.exceptions import InputError, OutputError
from pneuvib.sweep.sweep_definition import SweepDefinition

MANIFEST = "_sweep.json"
ROW_GROUP = 1 << 20  # rows per Parquet row group: a part is one group (a flush's rows)


class ResultStore:
    """Append-only Parquet parts in one folder, with the sweep's manifest.

    Args:
        path: The dataset folder; :meth:`prepare` creates it (and its parents).
    """

    def __init__(self, path: Union[str, Path]):
        self.path = Path(path)
        if self.path.exists() and not self.path.is_dir():
            raise OutputError(str(self.path), "exists and is not a Parquet dataset folder")

    def parts(self) -> list[Path]:
        """The committed part files."""
        return sorted(self.path.glob("part-*.parquet")) if self.path.is_dir() else []

    def manifest(self) -> Optional[dict]:
        """The stored definition, or None for a new folder."""
        file = self.path / MANIFEST
        if not file.is_file():
            return None
        try:
            return json.loads(file.read_text(encoding="utf-8"))
        except (OSError, ValueError) as error:
            raise OutputError(str(file), f"unreadable sweep manifest: {error}") from None

    def prepare(self, definition: SweepDefinition) -> None:
        """Check that ``definition`` may add to this dataset, then record it.

        Raises:
            InputError: The dataset holds another sweep, or rows without a
                manifest; nothing is changed then.
            OutputError: The folder cannot be created or written.
        """
        stored = self.manifest()
        if stored is None and self.parts():
            raise InputError.mismatch(str(self.path), ["it holds rows but no sweep definition (_sweep.json)"])
        runs = []
        if stored is not None:
            definition.check(stored, str(self.path))
            runs = stored["runs"]
        try:
            self.path.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise OutputError(str(self.path), error.strerror or str(error)) from None
        for leftover in self.path.glob(".part-*.tmp"):
            leftover.unlink()  # an interrupted write; its rows were not committed
        manifest = definition.manifest(runs)
        if manifest != stored:
            with atomic_path(self.path / MANIFEST) as temporary:
                temporary.write_text(json.dumps(manifest, indent=1), encoding="utf-8")

    def done_keys(self) -> set[str]:
        """Design keys already stored."""
        import pyarrow.parquet as parquet

        keys: set[str] = set()
        for part in self.parts():
            keys.update(parquet.read_table(part, columns=["design_key"]).column("design_key").to_pylist())
        return keys

    def append(self, rows) -> None:
        """Write rows as one new part, atomically: a ``pyarrow.Table``, a list of them (chunks whose
        columns may differ: a missing one is null), or a list of row dicts."""
        import pyarrow as arrow

        if isinstance(rows, list) and rows and isinstance(rows[0], dict):
            rows = rows_table(rows)
        elif isinstance(rows, list):
            rows = arrow.concat_tables(rows, promote_options="default") if rows else None
        if rows is None or rows.num_rows == 0:
            return
        self.commit(self.write_pending(rows))

    def write_pending(self, table) -> Path:
        """Write a ``pyarrow.Table`` as a pending part (``.part-*.tmp``, not yet a part of the dataset:
        :meth:`commit` makes it one; :meth:`prepare` removes those left over)."""
        import pyarrow.parquet as parquet

        temporary = self.path / f".part-{uuid.uuid4().hex}.parquet.tmp"
        parquet.write_table(table, temporary, row_group_size=ROW_GROUP)
        return temporary

    def commit(self, pending) -> None:
        """Make a pending part (:meth:`write_pending`) a part of the dataset, atomically: synced to
        disk, then renamed into place."""
        pending = Path(pending)
        with open(pending, "rb") as stream:
            os.fsync(stream.fileno())
        pending.replace(self.path / pending.name[1 : -len(".tmp")])

    def read(self):
        """Every stored row as a pandas DataFrame, sorted by the swept inputs."""
        import pandas

        parts = self.parts()
        if not parts:
            return pandas.DataFrame()
        table = pandas.concat([pandas.read_parquet(p) for p in parts], ignore_index=True)
        manifest = self.manifest()
        keys = [key for key in (manifest or {}).get("swept_keys", []) if key in table.columns]
        return table.sort_values(keys or ["design_key"], ignore_index=True, kind="stable")


def rows_table(rows: list[dict]):
    """Rows (dicts) as a ``pyarrow.Table``, its columns in the order they first appear, a row's
    missing value null (built column by column: twenty times faster than ``Table.from_pylist``)."""
    import pyarrow

    names = list(dict.fromkeys(name for row in rows for name in row))
    return pyarrow.table({name: [row.get(name) for row in rows] for name in names})
