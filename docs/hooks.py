"""MkDocs hooks: the pages that are generated from the code, so that they cannot drift from it.

- ``<!-- generated: machine-keys planar -->`` (or ``spatial``): every machine-file key with its
  unit, default, allowed values and meaning, from the schema (:func:`pneuvib.machine.schema.describe`).
- ``<!-- generated: plausibility -->``: the thresholds of the likely-unit-mistake warnings.
- ``<!-- generated: cli -->``: every command's options, from the argparse parsers.
- ``<!-- generated: exit-codes -->``: the command line's exit codes.

The built pages reference no outside host, so that the site works offline: the notebook
template's loaders of scripts from a CDN (mermaid, the Jupyter widget manager) are dropped.
No notebook here draws a mermaid diagram, and the design studio's widgets are live in Jupyter
only: its page shows the figures its cells drew.

The notebooks live in ``notebooks/`` (``docs/notebooks`` links there); the mkdocs-jupyter
plugin executes and renders them.
"""

from __future__ import annotations

import argparse
import re

MARKER = re.compile(r"<!-- generated: ([a-z-]+)(?: ([a-z]+))? -->")


def on_page_markdown(markdown, page, config, files):
    return MARKER.sub(lambda match: GENERATORS[match.group(1)](match.group(2)), markdown)


SCRIPT = re.compile(r"<script\b[^>]*>.*?</script>", re.S)
OUTSIDE = re.compile(r"""["']https?://(?!www\.w3\.org)""")  # a script that names a URL of an outside host


def on_post_page(output, page, config):
    return SCRIPT.sub(lambda match: "" if OUTSIDE.search(match.group(0)) else match.group(0), output)


def _cell(text) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def machine_keys(mobility: str) -> str:
    from pneuvib.machine.parameters import Machine
    from pneuvib.machine.schema import describe
    from pneuvib.machine.spatial_machine import SpatialMachine

    root = SpatialMachine if mobility == "spatial" else Machine
    lines = ["| key | unit | default | allowed | meaning |", "|---|---|---|---|---|"]
    for row in describe(root):
        default = "required" if row.required else ("unset" if row.default == "none" else f"`{row.default!r}`")
        lines.append(f"| `{row.key}` | {_cell(row.unit or '')} | {_cell(default)} | {_cell(row.allowed)} | {_cell(row.meaning)} |")
    return "\n".join(lines)


def plausibility(_=None) -> str:
    from pneuvib.machine import plausibility as module

    doc = module.__doc__
    return doc[doc.index("| unit") :].strip().replace("\\\\|", "\\|")


def exit_codes(_=None) -> str:
    from pneuvib.cli.main import EXIT_CODES

    return EXIT_CODES[0].upper() + EXIT_CODES[1:] + "."


def cli(_=None) -> str:
    from pneuvib.cli.main import build_parser

    parser = build_parser()
    (commands,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    sections = []
    for name, subparser in commands.choices.items():
        lines = [f"### `pneuvib {name}`", "", _cell(subparser.description or ""), "", "| option | value | meaning |", "|---|---|---|"]
        for action in subparser._actions:
            if isinstance(action, argparse._HelpAction):
                continue
            option = ", ".join(f"`{s}`" for s in action.option_strings) or f"`{action.dest}`"
            value = (
                ""
                if action.nargs == 0
                else _cell(action.metavar or (", ".join(map(str, action.choices)) if action.choices else action.dest.upper()))
            )
            meaning = _cell((action.help or "").replace("%%", "%"))
            lines.append(f"| {option} | {value} | {meaning} |")
        sections.append("\n".join(lines))
    return "\n\n".join(sections)


GENERATORS = {"machine-keys": machine_keys, "plausibility": plausibility, "exit-codes": exit_codes, "cli": cli}
