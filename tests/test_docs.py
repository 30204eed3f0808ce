"""The documentation site as built by ``mkdocs build --strict`` (.ci/run builds it before the tests):
it holds every machine-file key from the schema and the rendered notebooks, and references no
outside host, so that it works offline."""

from __future__ import annotations

import os
import re

import pytest

from conftest import REPOSITORY

SITE = REPOSITORY / "site"

if not (SITE / "index.html").is_file():
    if os.environ.get("CI"):
        raise RuntimeError("site/ is missing: .ci/run builds it with mkdocs build --strict before the tests")
    pytest.skip("the site is not built (pip install -e '.[docs]' && mkdocs build --strict)", allow_module_level=True)

PAGES = sorted(SITE.rglob("*.html"))
# a resource or link to another host: an attribute, a CSS url() or an import in a script
REFERENCE = re.compile(
    r"""(?:\b(?:src|href|action|data)\s*=\s*["']|url\(\s*["']?|import\(\s*["'])(https?:)?//(?!127\.0\.0\.1|localhost)([^/"')\s]+)"""
)


def test_no_page_references_an_outside_host():
    found = {}
    for page in PAGES:
        for match in REFERENCE.finditer(page.read_text(encoding="utf-8")):
            found.setdefault(match.group(2), page.relative_to(SITE))
    for style in SITE.rglob("*.css"):
        for match in REFERENCE.finditer(style.read_text(encoding="utf-8")):
            found.setdefault(match.group(2), style.relative_to(SITE))
    assert not found, found


def test_the_machine_file_page_has_every_schema_key():
    from pneuvib.machine.parameters import Machine
    from pneuvib.machine.schema import describe
    from pneuvib.machine.spatial_machine import SpatialMachine

    page = (SITE / "machine-file.html").read_text(encoding="utf-8")
    keys = {row.key for root in (Machine, SpatialMachine) for row in describe(root)}
    assert {"supports.stiffness", "legs.<name>.rod_pressure", "deck.inclination"} <= keys
    missing = [key for key in keys if f"<code>{key.replace('<', '&lt;').replace('>', '&gt;')}</code>" not in page]
    assert not missing, missing
    assert "1 kHz" in page and "2π" in page  # the plausibility thresholds' table


def test_the_notebooks_are_rendered_with_their_outputs():
    notebooks = sorted((REPOSITORY / "notebooks").glob("*.ipynb"))
    for notebook in notebooks:
        page = SITE / "notebooks" / f"{notebook.stem}.html"
        assert page.is_file(), page
        assert "data:image/png;base64," in page.read_text(encoding="utf-8"), f"{page.name} shows no figure"


def test_the_command_line_page_lists_every_option():
    from pneuvib.cli.main import build_parser

    page = (SITE / "cli.html").read_text(encoding="utf-8")
    parser = build_parser()
    subparsers = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    for name, subparser in subparsers.choices.items():
        assert f"pneuvib {name}" in page
        for action in subparser._actions:
            for option in [] if action.dest == "help" else action.option_strings:
                assert f"<code>{option}</code>" in page, (name, option)
