"""Each option's description, written once in its :class:`~zpnlos_cl.pipeline.options.Options`
field (``help`` in the metadata, as the command-line flags are made), rendered for the places
that show it: reconstruct()'s docstring and the reference table of docs/reconstruction.md
(``python -m zpnlos_cl.apps.cli.docs`` rewrites it)."""

from __future__ import annotations

import re
import textwrap

from .options import option_fields


# a size a user types (``64MB``, ``1.5GiB``): shown as code, being input, not a measured number
SIZE = re.compile(r"\b\d+(?:\.\d+)?\s?(?:[kKMGT]i?B)\b")


def flag_of(spec) -> str | None:
    """The option's command-line flag (None: the option has none)."""
    flag = spec.metadata.get("flag", "")
    if flag is None:
        return None
    return flag or "--" + spec.name.replace("_", "-")


def default_text(spec) -> str:
    """The field's default as the docs show it (``–`` where it is unset: its help says what
    is taken then)."""
    return "–" if spec.default in (None, "") else f"`{spec.default}`"


def markdown_table(fields=None) -> str:
    """The option reference: one row per field, in the fields' order."""
    rows = ["| option | flag | default | what it does |", "|---|---|---|---|"]
    for spec in option_fields() if fields is None else fields:
        flag = flag_of(spec)
        help_text = SIZE.sub(lambda m: f"`{m.group(0)}`", spec.metadata["help"].replace("|", "\\|"))
        rows.append(f"| `{spec.name}` | {f'`{flag}`' if flag else '–'} | {default_text(spec)} "
                    f"| {help_text} |")
    return "\n".join(rows) + "\n"


def docstring_list(indent: int = 12, width: int = 100, fields=None) -> str:
    """The options as a reST bullet list for a docstring, each ``name`` (default): help."""
    lines = []
    for spec in option_fields() if fields is None else fields:
        default = "" if spec.default in (None, "") else f" (default ``{spec.default}``)"
        text = f"* ``{spec.name}``{default}: {spec.metadata['help']}."
        lines += textwrap.wrap(text, width - indent, initial_indent=" " * indent,
                               subsequent_indent=" " * (indent + 2))
    return "\n".join(lines)
