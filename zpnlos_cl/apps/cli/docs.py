"""``python -m zpnlos_cl.apps.cli.docs [--check] [PAGE...]``: rewrite the option reference of
docs/reconstruction.md (between its ``BEGIN`` and ``END`` marks) from the fields of
``zpnlos_cl.Options``, the one place each option is described; ``--check`` only says whether
each page is up to date (exit 1 if not)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ...pipeline.option_docs import markdown_table
from ...pipeline.options import option_fields

BEGIN = ("<!-- options: generated from zpnlos_cl.Options by python -m zpnlos_cl.apps.cli.docs; "
         "edit the fields' help, not this table -->")
END = "<!-- options: end -->"
PAGES = (Path(__file__).resolve().parents[3] / "docs" / "reconstruction.md",)


def regenerate(text: str) -> str:
    """``text`` with the block between ``BEGIN`` and ``END`` made from the fields."""
    if BEGIN not in text or END not in text:
        raise ValueError("the page has no option table marks (BEGIN and END)")
    head, rest = text.split(BEGIN, 1)
    tail = rest.split(END, 1)[1]
    return f"{head}{BEGIN}\n{markdown_table(option_fields())}{END}{tail}"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m zpnlos_cl.apps.cli.docs",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only check; exit 1 if stale")
    parser.add_argument("pages", nargs="*", type=Path, default=list(PAGES))
    args = parser.parse_args(argv)
    stale = []
    for page in args.pages:
        text = page.read_text()
        fresh = regenerate(text)
        if fresh != text:
            stale.append(page)
            if not args.check:
                page.write_text(fresh)
                print(f"rewrote the option table of {page}")
    if args.check and stale:
        for page in stale:
            print(f"{page}: the option table is out of date; run python -m "
                  "zpnlos_cl.apps.cli.docs", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
