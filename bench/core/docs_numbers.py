"""Every measured number in the README and docs/ comes from a committed result file.

A number is *sourced* by a Markdown link to a JSON result file under ``bench/results/`` and the key
that holds it, its text the number as the page shows it:

    [14.8 s](bench/results/2026-12-14-vm/results.json#timing/runs/lens=rsd,storage=fly,backend=opencl/total_s)

The key is a path of ``/``-separated steps: a field of an object, an index of a list, ``*`` (every
element of a list, or value of an object: the value becomes a list), ``min`` or ``max`` (of such a
list) or ``field=value,field=value`` (the one element of a list whose fields have those values;
``%20`` for a space, ``%28``/``%29`` for parentheses, ``%2C`` for a comma). ``A:over:B`` is the
ratio of two keys.
The link text holds one number or a range ``a–b`` (a list's smallest and largest value), and a
unit that scales the stored value: ``ms`` of a key ending in ``_s``, ``KiB``/``MiB``/``GiB`` of
a key ending in ``bytes``, ``%`` of a key ending in ``share``/``fraction``. The number must
equal the stored value rounded as written (``8.6e-7``: two significant figures).

A number is *measured* — and so must be sourced — when it carries a unit of time (``s``,
``ms``, ``min``), of memory (``KiB``, ``MiB``, ``GiB``), a ratio (``×``, ``x``), a share (``%``)
or a rate (``captures / min``), or stands alone in a table cell; unless it is a bound (after
``≥``, ``≤``, ``<``, ``>``, ``±``, "at least", "at most", "up to", "under", "over"), inside code
(`` ` ``, fenced blocks), or its link names another file of the repository (a constant, a
formula). :func:`check_docs` lists every number without a source and every one that differs
from its source; ``bench/run.py --check`` and ``--check-docs`` run it.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path
from urllib.parse import unquote

ROOT = Path(__file__).resolve().parents[2]
PAGES = ("README.md", "docs/*.md")

NUMBER = r"[0-9][0-9,]*(?:\.[0-9]+)?(?:[eE][+-]?[0-9]+)?"
UNIT = (r"(?:\s?(?:×|x\b|%|ms\b|KiB\b|MiB\b|GiB\b)|\s(?:s\b|min\b|captures\s*/\s*min\b"
        r"|frames\s*/\s*s\b))")
MEASURED = re.compile(rf"(?<![\w.^/−-])({NUMBER}(?:\s?[–-]\s?{NUMBER})?){UNIT}")
BOUND = re.compile(r"(?:[≥≤<>±~]|\bat (?:least|most)|\bup to|\bunder|\bover|\bgoal|\btarget)"
                   r"\s*$")
LINK = re.compile(r"\[([^\]]+)\]\(([^)\s]+)\)")
FENCE = re.compile(r"^(```|~~~)")
CODE = re.compile(r"`[^`]*`")


class NoValue(Exception):
    """A key that does not lead to a value."""


def step(value, part: str):
    """One step of a key (module notes) from ``value``."""
    if part == "*" and isinstance(value, (list, dict)):
        return list(value.values() if isinstance(value, dict) else value)
    if part in ("min", "max") and isinstance(value, list):
        numbers = [v for v in value if isinstance(v, (int, float)) and not isinstance(v, bool)]
        if not numbers:
            raise NoValue(f"no numbers for {part}")
        return (min if part == "min" else max)(numbers)
    if isinstance(value, list) and "=" in part:
        wanted = [[unquote(t) for t in p.split("=", 1)] for p in part.split(",")]
        if any(len(pair) != 2 for pair in wanted):  # a comma inside a value: write it %2C
            raise NoValue(f"{part} is not field=value,field=value (a comma in a value is %2C)")
        found = [v for v in value if isinstance(v, dict) and all(
            str(v.get(k)) == w or _same_number(v.get(k), w) for k, w in wanted)]
        if len(found) != 1:
            raise NoValue(f"{len(found)} elements match {part}")
        return found[0]
    part = unquote(part)
    if isinstance(value, list):
        try:
            return value[int(part)]
        except (ValueError, IndexError):
            raise NoValue(f"no element {part}") from None
    if isinstance(value, dict) and part in value:
        return value[part]
    raise NoValue(f"no field {part}")


def _same_number(value, text: str) -> bool:
    try:
        return isinstance(value, (int, float)) and float(text) == float(value)
    except ValueError:
        return False


def lookup(data, key: str):
    """The value at ``key`` (module notes) in ``data``; a list where a step is ``*``."""
    if ":over:" in key:
        top, bottom = key.split(":over:", 1)
        a, b = lookup(data, top), lookup(data, bottom)
        if isinstance(a, list) or isinstance(b, list):
            raise NoValue("a ratio of lists")
        return a / b
    values, spread = [data], False
    for part in [p for p in key.strip("/").split("/") if p]:
        if part in ("min", "max") and spread:  # over every value gathered so far
            values, spread = [step(values, part)], False
            continue
        values = [step(v, part) for v in values]
        if part == "*":
            values, spread = [x for v in values for x in v], True
    return values if spread else values[0]


def unit_step(key: str) -> str:
    """The step of a key that names the stored unit: the last field ending in ``_s``, ``_ms`` or
    holding ``bytes``, ``share``, ``fraction`` or ``seconds`` (else the last step)."""
    steps = [unquote(p) for p in key.split(":over:")[0].strip("/").split("/") if p]
    for part in reversed(steps):
        if re.search(r"(_s|_ms)$|_s_|bytes|share|fraction|seconds", part):
            return part
    return steps[-1] if steps else ""


def scale(text_unit: str, key: str) -> float:
    """What the stored value is multiplied by before it is compared with the text."""
    unit = text_unit.strip()
    if ":over:" in key:  # a ratio: the units cancel
        return 100.0 if unit == "%" else 1.0
    last = unit_step(key)
    if last.endswith("_s") or last == "seconds" or "_s_" in last:
        return {"ms": 1e3, "min": 1 / 60}.get(unit, 1.0)
    if "bytes" in last:
        return {"KiB": 2.0**-10, "MiB": 2.0**-20, "GiB": 2.0**-30}.get(unit, 1.0)
    if unit == "%" and ("share" in last or "fraction" in last):
        return 100.0
    return 1.0


def rounds_to(value: float, text: str) -> bool:
    """Whether ``value`` shows as ``text`` (the digits as written)."""
    text = text.replace(",", "")
    shown = float(text)
    mantissa, _, exponent = text.lower().partition("e")
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    step_size = 10.0 ** (-decimals + (int(exponent) if exponent else 0))
    return math.isfinite(value) and abs(value - shown) <= step_size / 2 * (1 + 1e-9) + 1e-12


def numbers_in(text: str) -> tuple[list[str], str]:
    """The numbers of a link text (one, or a range's two) and its unit."""
    match = re.search(rf"({NUMBER})(?:\s?[–-]\s?({NUMBER}))?\s?(×|x\b|%|ms|KiB|MiB|GiB|min|s)?",
                      text)
    if not match:
        return [], ""
    return [n for n in match.group(1, 2) if n], match.group(3) or ""


def check_link(text: str, target: str, page: Path, root: Path) -> str | None:
    """The problem with one sourced number (None: it matches its source)."""
    path, _, key = target.partition("#")
    file = (page.parent / unquote(path)).resolve()
    if not file.is_file():
        return f"its source {path} does not exist"
    if not key:
        return f"its link to {path} names no key"
    try:
        value = lookup(json.loads(file.read_text()), key)
    except NoValue as error:
        return f"{path}#{key}: {error}"
    numbers, unit = numbers_in(text)
    if not numbers:
        return "its link text holds no number"
    factor = scale(unit, key)
    if isinstance(value, list):
        values = [v for v in value if isinstance(v, (int, float))]
        if not values:
            return f"{path}#{key} holds no numbers"
        value = [min(values), max(values)] if len(numbers) == 2 else values
        if len(numbers) == 1 and len(set(values)) != 1:
            return f"{path}#{key} holds several values; write the range"
        value = value if len(numbers) == 2 else [values[0]]
    else:
        value = [value]
    if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
        return f"{path}#{key} is not a number ({value[0]!r})"
    for shown, stored in zip(numbers, value):
        if not rounds_to(stored * factor, shown):
            return f"{shown} differs from {path}#{key} = {stored * factor:.6g}"
    return None


def prose_lines(text: str):
    """``(line number, line)`` of the lines outside fenced code blocks."""
    fenced = False
    for number, line in enumerate(text.splitlines(), 1):
        if FENCE.match(line.strip()):
            fenced = not fenced
            continue
        if not fenced:
            yield number, line


def problems_of_page(page: Path, root: Path) -> list[str]:
    """Every unsourced or wrong number of one Markdown page, one line each."""
    out = []
    name = page.relative_to(root).as_posix()
    for number, line in prose_lines(page.read_text()):
        line = CODE.sub("``", line)
        where = f"{name}:{number}"

        def sourced(match):
            text, target = match.group(1), match.group(2)
            if target.split("#")[0].endswith(".json"):
                problem = check_link(text, target, page, root)
                if problem:
                    out.append(f"{where}: [{text}] {problem}")
                return " <sourced> "
            local = not re.match(r"[a-z]+:", target) and not target.startswith("#")
            if local and (page.parent / unquote(target.split("#")[0])).exists():
                return " <defined> "  # a constant or formula in the repository
            return text

        rest = LINK.sub(sourced, line)
        for match in MEASURED.finditer(rest):
            if BOUND.search(rest[:match.start()]):
                continue
            out.append(f"{where}: {match.group(0).strip()!r} has no source (link it to the "
                       "result file and key it comes from)")
        if rest.lstrip().startswith("|") and not re.fullmatch(r"\|[\s|:-]+\|?", rest.strip()):
            for cell in rest.strip().strip("|").split("|"):
                if re.fullmatch(rf"\s*\**{NUMBER}\**\s*", cell) and not MEASURED.search(cell):
                    out.append(f"{where}: table cell {cell.strip()!r} has no source")
    return out


def pages(root: Path = ROOT) -> list[Path]:
    """The Markdown pages checked: the README and every page of docs/."""
    found = []
    for pattern in PAGES:
        found += sorted(root.glob(pattern))
    return found


def check_docs(root: Path = ROOT) -> list[str]:
    """Problems with the numbers of the README and docs/ (empty: every one sourced and equal)."""
    out = []
    for page in pages(Path(root)):
        out += problems_of_page(page, Path(root))
    return out
