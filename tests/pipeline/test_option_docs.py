"""Each option is described once, in its field's metadata (``Options``): the reference table of
docs/reconstruction.md and reconstruct()'s docstring are generated from it
(``python -m zpnlos_cl.apps.cli.docs``), so neither can disagree with the fields."""

from __future__ import annotations

import dataclasses
import re
import subprocess
import sys
from pathlib import Path

from zpnlos_cl import Options, reconstruct
from zpnlos_cl.apps.cli import docs
from zpnlos_cl.pipeline.options import OPTION_NAMES, option_fields

ROOT = Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "reconstruction.md"


def table_names(text: str) -> list[str]:
    """The option names in the first column of the generated table of a page."""
    block = text.split(docs.BEGIN, 1)[1].split(docs.END, 1)[0]
    return re.findall(r"^\| `([a-z_]+)` \|", block, re.M)


def test_the_docs_table_lists_exactly_the_fields_in_their_order():
    assert table_names(PAGE.read_text()) == list(OPTION_NAMES)


def test_the_docs_are_what_the_generator_writes_from_the_fields():
    text = PAGE.read_text()
    assert docs.regenerate(text) == text, "run python -m zpnlos_cl.apps.cli.docs"


def test_a_new_field_appears_in_the_table_without_an_edit(monkeypatch):
    extra = dataclasses.make_dataclass("Wider", [(
        "time_gate", object, dataclasses.field(default=None, metadata=dict(
            help="the time window to keep, metres", flag="", check=None, argparse={})))],
        bases=(Options,), frozen=True)
    monkeypatch.setattr(docs, "option_fields", lambda: [
        f for f in dataclasses.fields(extra) if f.init])
    assert table_names(docs.regenerate(PAGE.read_text()))[-1] == "time_gate"


def test_a_stale_page_is_refused_by_the_generators_check(tmp_path):
    page = tmp_path / "page.md"
    page.write_text(PAGE.read_text().replace("| `lens` |", "| `lens_old` |", 1))
    done = subprocess.run([sys.executable, "-m", "zpnlos_cl.apps.cli.docs", "--check",
                           str(page)], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert done.returncode == 1 and "out of date" in done.stderr


def test_the_docstring_describes_every_option_from_its_field():
    doc = reconstruct.__doc__
    for spec in option_fields():
        assert f"``{spec.name}``" in doc, spec.name
        first = spec.metadata["help"].split(";")[0].split(" (")[0]
        assert first in " ".join(doc.split()), spec.name
    # the defaults the planner took over are the fields' (not native sampling, not reikna)
    assert "``native`` (the capture's lattice, default)" not in doc
    assert "``reikna`` (default)" not in doc


def test_the_planner_table_names_only_options_with_their_defaults():
    text = PAGE.read_text().split("## The planner's choices", 1)[1].split("\n## ", 1)[0]
    rows = re.findall(r"^\| `([a-z_]+)` \| ([^|]+) \|", text, re.M)
    assert rows and {name for name, _ in rows} <= set(OPTION_NAMES)
    defaults = {f.name: f.default for f in option_fields()}
    for name, shown in rows:
        if isinstance(defaults[name], str):
            assert shown.strip() == f"`{defaults[name]}`", name
