"""Bring the README's and docs' measured numbers to a newer run of the benchmark.

``python -m bench.core.docs_refresh OLD=NEW [OLD=NEW ...]`` points every sourced number's link
(:mod:`bench.core.docs_numbers`) from result folder ``bench/results/OLD`` to ``bench/results/NEW`` —
where the new folder's file holds the same key — and writes the number its new source holds, as
the old text wrote it (the same decimals, unit and range form). It prints every number that
moved by more than ``NOTE_CHANGE`` (10 %), with its line: the prose around those is for a person
to read again. A link whose key the new file lacks keeps its old source (and is printed), and a
new run's file that cannot be traced to a clean commit of this history is named first (the check
refuses it).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from urllib.parse import unquote

from bench.core.docs_numbers import (LINK, ROOT, NoValue, lookup, numbers_in, pages,
                                     provenance_problem, scale)

NOTE_CHANGE = 0.10


def render(value: float, like: str) -> str:
    """``value`` written as ``like`` is written: its decimals, or its significant figures in
    exponent form."""
    like = like.replace(",", "")
    mantissa, _, exponent = like.lower().partition("e")
    if exponent:
        digits = len(mantissa.replace(".", "").lstrip("-").lstrip("0")) or 1
        return f"{value:.{max(0, digits - 1)}e}".replace("e-0", "e-").replace("e+0", "e")
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    return f"{value:.{decimals}f}"


def refresh_link(text: str, target: str, page: Path, moves: dict) -> tuple[str, str, list]:
    """The new (text, target) of one link, and the (old, new) numbers that moved much."""
    path, _, key = target.partition("#")
    new_path, named = path, False
    for old, new in moves.items():  # OLD=OLD: a run redone into its own folder
        named = named or f"bench/results/{old}/" in path
        new_path = new_path.replace(f"bench/results/{old}/", f"bench/results/{new}/")
    if not named or not key:
        return text, target, []
    file = (page.parent / unquote(new_path)).resolve()
    try:
        value = lookup(json.loads(file.read_text()), key)
    except (OSError, ValueError, NoValue):
        return text, target, [(text, "its key is not in the new file")]
    numbers, unit = numbers_in(text)
    factor = scale(unit, key)
    values = value if isinstance(value, list) else [value]
    values = [v * factor for v in values if isinstance(v, (int, float))]
    if not numbers or not values:
        return text, target, [(text, "no number")]
    shown = [min(values), max(values)] if len(numbers) == 2 else [values[0]]
    new_text, moved = text, []
    for old_number, new_value in zip(numbers, shown):
        new_number = render(new_value, old_number)
        old_value = float(old_number.replace(",", ""))
        if old_value and abs(new_value - old_value) > NOTE_CHANGE * abs(old_value):
            moved.append((old_number, new_number))
        new_text = new_text.replace(old_number, new_number, 1)
    return new_text, f"{new_path}#{key}", moved


def refresh(moves: dict, root: Path = ROOT) -> list[str]:
    """Rewrite every page (module notes); the lines to read again, first the new runs' files
    that the check will refuse (:func:`bench.core.docs_numbers.provenance_problem`)."""
    notes = []
    for new in sorted(set(moves.values())):
        for file in sorted((Path(root) / "bench" / "results" / new).glob("*.json")):
            problem = provenance_problem(file, root)
            if problem:
                notes.append(f"{file.relative_to(root)}: {problem}")
    for page in pages(root):
        lines = page.read_text().splitlines(keepends=True)
        for number, line in enumerate(lines):
            def replace(match):
                text, target = match.group(1), match.group(2)
                if not target.split("#")[0].endswith(".json"):
                    return match.group(0)
                new_text, new_target, moved = refresh_link(text, target, page, moves)
                for old, new in moved:
                    notes.append(f"{page.relative_to(root)}:{number + 1}: {old} -> {new}")
                return f"[{new_text}]({new_target})"
            lines[number] = LINK.sub(replace, line)
        page.write_text("".join(lines))
    return notes


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    moves = dict(arg.split("=", 1) for arg in argv if "=" in arg)
    if not moves or len(moves) != len(argv):
        print("usage: python -m bench.core.docs_refresh OLD=NEW [OLD=NEW ...]", file=sys.stderr)
        return 2
    for note in refresh(moves):
        print(note)
    return 0


if __name__ == "__main__":
    sys.exit(main())
