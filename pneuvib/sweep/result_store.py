"""A sweep's results as a Parquet dataset written part by part, so a sweep can resume.

The output path is a folder of ``part-*.parquet`` files (pandas and pyarrow
read it as one table). Each part is written beside its final name and
renamed into place, so a killed sweep leaves only whole parts; a resumed
sweep reads the row ids already stored and evaluates only the others, so no
row is lost or stored twice.
"""

from __future__ import annotations

import os
import uuid
from pathlib import Path
from typing import Union

from pneuvib.exceptions import OutputError


class ResultStore:
    """Append-only Parquet parts in one folder.

    Args:
        path: The dataset folder (created if missing; its parent must exist).
    """

    def __init__(self, path: Union[str, Path]):
        self.path = Path(path)
        if not self.path.parent.is_dir():
            raise OutputError(str(self.path), f"folder '{self.path.parent}' does not exist")
        if self.path.exists() and not self.path.is_dir():
            raise OutputError(str(self.path), "exists and is not a Parquet dataset folder")
        self.path.mkdir(exist_ok=True)
        for leftover in self.path.glob(".part-*.tmp"):
            leftover.unlink()  # an interrupted write; its rows were not committed

    def done_ids(self) -> set[int]:
        """Row ids already stored."""
        import pyarrow.parquet as parquet

        ids: set[int] = set()
        for part in sorted(self.path.glob("part-*.parquet")):
            ids.update(parquet.read_table(part, columns=["row_id"]).column("row_id").to_pylist())
        return ids

    def append(self, rows: list[dict]) -> None:
        """Write rows as one new part, atomically."""
        if not rows:
            return
        import pyarrow as arrow
        import pyarrow.parquet as parquet

        name = f"part-{uuid.uuid4().hex}.parquet"
        temporary = self.path / f".{name}.tmp"
        parquet.write_table(arrow.Table.from_pylist(rows), temporary)
        with open(temporary, "rb") as stream:
            os.fsync(stream.fileno())
        temporary.replace(self.path / name)

    def read(self):
        """Every stored row as a pandas DataFrame, sorted by row id."""
        import pandas

        parts = sorted(self.path.glob("part-*.parquet"))
        if not parts:
            return pandas.DataFrame()
        return pandas.concat([pandas.read_parquet(p) for p in parts], ignore_index=True).sort_values("row_id", ignore_index=True)
