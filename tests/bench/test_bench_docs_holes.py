"""What the docs checker (``bench/core/docs_numbers.py``) must not let through: a constant linked
to code that differs from the code, load averages, numbers with their unit in words, a bare
measured number in prose, a bound or an approximation with no source, a second number inside one
link, and a result that cannot be traced to a clean commit of this history. Each test doctors a
page the way the hole was found."""

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from bench.core import docs_numbers  # noqa: E402


def head() -> str:
    return subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True,
                          text=True, check=True).stdout.strip()


@pytest.fixture
def pages(tmp_path):
    """A copy of the README and docs/, the rest of the checkout beside them."""
    shutil.copy(ROOT / "README.md", tmp_path / "README.md")
    shutil.copytree(ROOT / "docs", tmp_path / "docs")
    for name in ("bench", "zpnlos_cl", "kernels_cl", "tests"):
        (tmp_path / name).symlink_to(ROOT / name)
    return tmp_path


def a_result(root: Path, data: dict, provenance: dict | None = "clean") -> str:
    """A result file under ``root/results/run/r.json`` (its provenance: a clean tree at this
    checkout's HEAD unless given); its link path from ``root``."""
    folder = root / "results" / "run"
    folder.mkdir(parents=True, exist_ok=True)
    record = {"commit": head(), "clean": True} if provenance == "clean" else provenance
    payload = dict(data) if record is None else dict(data, provenance=record)
    (folder / "r.json").write_text(json.dumps(payload))
    return "results/run/r.json"


def problems_with(root: Path, text: str) -> list[str]:
    (root / "README.md").write_text(text + "\n")
    return docs_numbers.check_docs(root)


# -- a constant linked to the code --------------------------------------------------------------
def test_a_constant_linked_to_code_that_differs_from_the_code_fails(pages):
    readme = pages / "README.md"
    text = readme.read_text()
    link = re.search(r"\[1 %\]\((zpnlos_cl/pipeline/choices\.py[^)]*)\)", text)
    assert link, "the README links asm's 1 % tolerance to the code"
    readme.write_text(text.replace(link.group(0), f"[5 %]({link.group(1)})"))
    problems = docs_numbers.check_docs(pages)
    assert len(problems) == 1 and "README.md" in problems[0], problems


def test_a_number_linked_to_code_names_the_constant_and_equals_its_value(tmp_path):
    (tmp_path / "consts.py").write_text("BLOCK = 64 * 2**20  # bytes\nTOL = 1e-2\nSCALE = 0.4\n")
    assert problems_with(tmp_path, "Blocks of [64 MiB](consts.py#BLOCK), within [1 %]"
                                   "(consts.py#TOL), [0.4](consts.py#SCALE) times") == []
    assert "differs from consts.py#BLOCK" in problems_with(
        tmp_path, "Blocks of [32 MiB](consts.py#BLOCK).")[0]
    assert "name the constant" in problems_with(tmp_path, "Blocks of [64 MiB](consts.py).")[0]
    assert "no constant NOPE" in problems_with(tmp_path, "Blocks of [64 MiB](consts.py#NOPE).")[0]
    assert problems_with(tmp_path, "See [the code](consts.py) and [TOL](consts.py#TOL).") == []


# -- load averages ------------------------------------------------------------------------------
def test_every_load_average_on_the_pages_is_checked(pages):
    found = 0
    for page in docs_numbers.pages(pages):
        text = page.read_text()
        for match in re.finditer(r"load average \[?([0-9]+\.[0-9]+)", text):
            found += 1
            doctored = f"{float(match.group(1)) + 1:.{len(match.group(1).split('.')[1])}f}"
            page.write_text(text[:match.start(1)] + doctored + text[match.end(1):])
            problems = [p for p in docs_numbers.check_docs(pages)
                        if p.startswith(page.relative_to(pages).as_posix())]
            assert problems, f"{page.name}: load average {match.group(1)} -> {doctored} passed"
            page.write_text(text)
    assert found >= 2  # the batch run and the defaults run


def test_a_load_average_written_in_prose_needs_a_source(tmp_path):
    assert problems_with(tmp_path, "Measured at load average 0.8 on 2 cores.")


# -- units in words, bare numbers, bounds, two numbers in one link -------------------------------
@pytest.mark.parametrize("measured", ["9 times faster", "12-fold faster", "90 percent of it",
                                      "in 3 seconds", "in 12 µs", "2 GB of memory",
                                      "at 7 GB/s", "in 1.9 h", "12 us", "512 MB", "40 kB",
                                      "3.5 minutes", "2 hours", "0.8 ns"])
def test_a_number_with_its_unit_in_words_needs_a_source(tmp_path, measured):
    problems = problems_with(tmp_path, f"The run took it {measured} here.")
    assert len(problems) == 1 and "has no source" in problems[0], problems


@pytest.mark.parametrize("sentence", ["bZP reaches an RMSE 0.0042 on the R.",
                                      "a speed-up of 4.2 over tal", "a speedup of 4.2",
                                      "the error is 8.6e-7 at most planes",
                                      "its throughput was 31.5 captures"])
def test_a_bare_measured_number_in_prose_needs_a_source(tmp_path, sentence):
    problems = problems_with(tmp_path, sentence)
    assert len(problems) == 1 and "has no source" in problems[0], problems


@pytest.mark.parametrize("sentence", ["OpenCL is over 40× faster.", "it is ~50× faster",
                                      "about 12 s a frame", "≈ 3 s a plane",
                                      "it differs by under 7 % from fly", "up to 2.5× faster"])
def test_a_bound_or_an_approximation_needs_a_source(tmp_path, sentence):
    problems = problems_with(tmp_path, sentence)
    assert len(problems) == 1 and "has no source" in problems[0], problems


def test_a_goal_or_a_target_column_is_not_a_measurement(tmp_path):
    assert problems_with(tmp_path, "The goal: at least 2×, under 7 %. Our target is ≥ 3×.") == []
    table = ("| what | measured | target |\n|---|---|---|\n| pulse | x | at least 5×, then at "
             "least 10× at an RMSE of at most 0.02 |")
    assert problems_with(tmp_path, table) == []
    assert problems_with(tmp_path, table.replace("| target |", "| other |"))


def test_a_sourced_bound_must_hold(tmp_path):
    path = a_result(tmp_path, {"ratio": 45.0})
    assert problems_with(tmp_path, f"OpenCL is [over 40×]({path}#ratio) faster.") == []
    assert problems_with(tmp_path, f"OpenCL is [under 50×]({path}#ratio) faster.") == []
    assert "does not hold" in problems_with(tmp_path, f"OpenCL is [over 50×]({path}#ratio).")[0]
    assert "does not hold" in problems_with(tmp_path, f"It is [at most 40×]({path}#ratio).")[0]


def test_a_second_number_inside_one_link_fails(tmp_path):
    path = a_result(tmp_path, {"total_s": 14.8})
    assert problems_with(tmp_path, f"It took [14.8 s]({path}#total_s).") == []
    problems = problems_with(tmp_path, f"It took [14.8 s, then 3.0 s]({path}#total_s).")
    assert len(problems) == 1 and "one number" in problems[0], problems


# -- provenance ---------------------------------------------------------------------------------
def test_a_result_of_a_tree_with_uncommitted_changes_fails(tmp_path):
    path = a_result(tmp_path, {"total_s": 2.0}, {"commit": head(), "clean": False})
    problems = problems_with(tmp_path, f"It took [2.0 s]({path}#total_s).")
    assert len(problems) == 1 and "uncommitted changes" in problems[0], problems


@pytest.mark.parametrize("record", [None, {"clean": True}, {"commit": None, "clean": True}])
def test_a_result_that_records_no_commit_fails(tmp_path, record):
    path = a_result(tmp_path, {"total_s": 2.0}, record)
    problems = problems_with(tmp_path, f"It took [2.0 s]({path}#total_s).")
    assert len(problems) == 1 and "no commit" in problems[0], problems


def test_a_result_of_a_commit_outside_this_history_fails(tmp_path):
    path = a_result(tmp_path, {"total_s": 2.0}, {"commit": "0" * 40, "clean": True})
    problems = problems_with(tmp_path, f"It took [2.0 s]({path}#total_s).")
    assert len(problems) == 1 and "not an ancestor" in problems[0], problems


def test_every_record_of_a_result_file_is_traced(tmp_path):
    """A part re-measured into the file (``--only-timing``) carries its own record: it too."""
    path = a_result(tmp_path, {"timing": {"total_s": 2.0, "provenance": {"commit": head(),
                                                                          "clean": False}}})
    problems = problems_with(tmp_path, f"It took [2.0 s]({path}#timing/total_s).")
    assert len(problems) == 1 and "uncommitted changes" in problems[0], problems


def test_the_committed_pages_cite_only_clean_runs_of_this_history():
    cited = set()
    for page in docs_numbers.pages(ROOT):
        for match in docs_numbers.LINK.finditer(page.read_text()):
            target = match.group(2).split("#")[0]
            if target.endswith(".json"):
                cited.add((page.parent / target).resolve())
    assert cited
    for file in sorted(cited):
        assert docs_numbers.provenance_problem(file, ROOT) is None, file
