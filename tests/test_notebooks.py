"""Every notebook runs top to bottom and shows a figure.

The documentation build (``mkdocs build --strict``, which .ci/run runs before the tests) executes
every notebook with errors not allowed and renders it to ``site/notebooks``. A rendered page newer
than the notebook and than every file of the package is that run's result, and is checked as it
is; otherwise the notebook is executed here.
"""

from __future__ import annotations

import pytest

from conftest import REPOSITORY

nbclient = pytest.importorskip("nbclient")
nbformat = pytest.importorskip("nbformat")

NOTEBOOKS = sorted((REPOSITORY / "notebooks").glob("*.ipynb"))
SOURCES = max(path.stat().st_mtime for path in (REPOSITORY / "pneuvib").rglob("*") if path.is_file())


def rendered(path):
    """The notebook's page in the built site, if it is newer than the notebook and the package."""
    page = REPOSITORY / "site" / "notebooks" / f"{path.stem}.html"
    if page.is_file() and page.stat().st_mtime > max(path.stat().st_mtime, SOURCES):
        return page
    return None


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_runs(path, tmp_path):
    page = rendered(path)
    if page is not None:  # executed by the site's build, which fails on any cell's error
        assert "data:image/png;base64," in page.read_text(encoding="utf-8"), "the notebook shows no figure"
        return
    notebook = nbformat.read(path, as_version=4)
    client = nbclient.NotebookClient(notebook, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}})
    client.execute()
    errors = [o for cell in notebook.cells if cell.cell_type == "code" for o in cell.outputs if o.output_type == "error"]
    assert not errors
    images = [o for cell in notebook.cells if cell.cell_type == "code" for o in cell.outputs if "image/png" in o.get("data", {})]
    assert images, "the notebook shows no figure"
