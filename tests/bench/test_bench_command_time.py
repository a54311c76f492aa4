"""The command-time experiment's record is checked for what it claims: ratios and medians that
its times give, every number finite, provenance recorded; its report shows every scene."""

import copy

from bench.command_time.check import check_command_time, verdicts
from bench.command_time.report import table
from bench.command_time.run import medians


def scene(name, warm_runs, fk, empty=None, fk_command=None):
    warm = sorted(warm_runs)[len(warm_runs) // 2] if len(warm_runs) % 2 else \
        sum(sorted(warm_runs)[len(warm_runs) // 2 - 1:len(warm_runs) // 2 + 1]) / 2
    record = {"scene": name, "storage": "fly", "warm_runs_s": warm_runs, "warm_s": warm,
              "fk_s": fk, "warm_over_fk": warm / fk, "startup_s": 0.5,
              "breakdown": {"compile": 0.1, "propagation": 1.0, "outside_s": 1.0}}
    if empty is not None:
        record |= {"empty_s": empty, "empty_over_warm": empty / warm}
    if fk_command is not None:
        record |= {"fk_command_s": fk_command, "warm_over_fk_command": warm / fk_command}
    return record


def record_of(*scenes):
    return {"flags": ["--lens", "rsd"], "repeats": 2, "scenes": list(scenes),
            "medians": medians(list(scenes)), "provenance": {"commit": "abc"}}


def test_a_record_whose_numbers_follow_from_its_times_passes_and_says_its_verdicts():
    record = record_of(scene("a", [2.0, 3.0], 4.0, empty=6.0), scene("b", [5.0, 5.0], 2.0),
                       scene("c", [1.0, 1.0], 2.0))
    assert check_command_time(record) == []
    assert record["medians"]["warm_over_fk"] == 0.625
    assert verdicts(record)["warm_over_fk"]["met"] is True
    assert verdicts(record)["empty_over_warm_max"] == {"target": 3.0, "value": 2.4, "met": True}
    rows = table(record)
    assert len([r for r in rows if r.startswith("| ") and "scene" not in r]) == 3


def test_a_ratio_or_median_that_the_times_do_not_give_is_named():
    record = record_of(scene("a", [2.0, 3.0], 4.0, empty=6.0), scene("b", [5.0, 5.0], 2.0))
    wrong = copy.deepcopy(record)
    wrong["scenes"][0]["warm_over_fk"] = 0.1
    wrong["scenes"][0]["empty_over_warm"] = 9.0
    wrong["scenes"][1]["warm_s"] = 4.0
    wrong["medians"]["warm_over_fk"] = 0.2
    problems = check_command_time(wrong)
    assert any("a: warm_over_fk is not" in p for p in problems)
    assert any("a: empty_over_warm is not" in p for p in problems)
    assert any("b: warm_s is not the median" in p for p in problems)
    assert any("median warm / f-k" in p for p in problems)
    unstamped = dict(record, provenance=None)
    assert check_command_time(unstamped) == ["command-time: no provenance"]


def test_f_k_as_a_whole_command_gives_the_like_for_like_ratio():
    """Beside f-k's arithmetic alone, f-k as a whole command (start, read, migrate, write): its
    ratio follows from the times, its median is the scenes', and a wrong one is named."""
    record = record_of(scene("a", [2.0, 2.0], 1.0, fk_command=2.5),
                       scene("b", [3.0, 3.0], 1.0, fk_command=2.0),
                       scene("c", [4.0, 4.0], 1.0, fk_command=4.0))
    assert check_command_time(record) == []
    assert record["medians"]["warm_over_fk_command"] == 1.0
    assert any("| 2.50 | 0.80 |" in row for row in table(record))
    wrong = copy.deepcopy(record)
    wrong["scenes"][1]["warm_over_fk_command"] = 0.5
    assert any("b: warm_over_fk_command is not" in p for p in check_command_time(wrong))


def test_a_record_written_before_the_preparation_timing_was_renamed_still_reads():
    """The breakdown's ``preparation`` was ``setup`` in results written before (bench/results):
    the table reads either name into the same column."""
    old, new = scene("a", [2.0, 3.0], 4.0), scene("a", [2.0, 3.0], 4.0)
    old["breakdown"]["setup"] = 0.25
    new["breakdown"]["preparation"] = 0.25
    assert table(record_of(old)) == table(record_of(new))
    assert "| 0.25 |" in table(record_of(old))[2] and "preparation s" in table(record_of(old))[0]



def test_the_command_again_in_one_process_gives_its_ratio_to_f_k():
    """The command run again in the process that ran it (imports loaded, programs built): its
    median is its runs', its ratio to f-k's arithmetic follows, the scenes' median is the
    record's, and a wrong one is named."""
    scenes = [scene("a", [2.0, 2.0], 1.0), scene("b", [3.0, 3.0], 1.0),
              scene("c", [4.0, 4.0], 2.0)]
    for s, runs in zip(scenes, ([0.5, 0.7], [0.4, 0.4], [1.0, 3.0])):
        again = sum(runs) / 2
        s |= {"again_runs_s": runs, "again_s": again, "again_over_fk": again / s["fk_s"]}
    record = record_of(*scenes)
    assert check_command_time(record) == []
    assert record["medians"]["again_over_fk"] == 0.6  # 0.6, 0.4, 1.0
    assert any("| 0.60 | 0.60 |" in row for row in table(record))
    wrong = copy.deepcopy(record)
    wrong["scenes"][0]["again_s"] = 0.9
    wrong["scenes"][2]["again_over_fk"] = 2.0
    problems = check_command_time(wrong)
    assert any("a: again_s is not the median" in p for p in problems)
    assert any("c: again_over_fk is not" in p for p in problems)


def test_the_import_costs_time_fresh_interpreters_and_know_code_without_the_host_fft(tmp_path):
    """``imports``: scipy.fft's import and the host FFT's load timed in fresh interpreters of
    this checkout (positive seconds); a checkout without ``zpnlos_cl/host_fft.py`` (the code
    before it) has no host FFT to time; a statement that fails is raised, not timed."""
    from pathlib import Path

    import pytest

    from bench.command_time.run import import_costs, import_seconds

    checkout = Path(__file__).resolve().parents[2]
    costs = import_costs(checkout)
    assert costs["scipy_fft_s"] > 0 and costs["host_fft_s"] > 0
    (tmp_path / "zpnlos_cl").mkdir()
    (tmp_path / "zpnlos_cl" / "__init__.py").write_text("")
    assert import_costs(tmp_path)["host_fft_s"] is None
    with pytest.raises(RuntimeError, match="no_such_module"):
        import_seconds(checkout, "import no_such_module")


def test_the_known_shape_runs_time_each_next_capture_once_after_the_first(tmp_path):
    """``known_shape``: the first capture's command fills one cache folder, then each other
    capture's command runs once in it: one positive time per other capture, named by its file."""
    from pathlib import Path

    from bench.command_time.run import known_shape_runs
    from zpnlos_cl.apps.cli.main import main

    files = []
    for name, side in (("a", "1.0"), ("b", "1.5")):
        path = tmp_path / f"{name}.h5"
        assert main(["synth", "point", "-o", str(path), "--wall-points", "8", "--wall-size",
                     side, "--quiet"]) == 0
        files.append(path)
    checkout = Path(__file__).resolve().parents[2]
    known = known_shape_runs(checkout, files)
    assert known["after"] == "a"
    assert list(known["first_run_s"]) == ["b"] and known["first_run_s"]["b"] > 0


def test_a_timed_command_reports_the_cpu_time_and_page_faults_it_used(tmp_path):
    """``timed_usage``: the command's own CPU seconds and minor page faults (what a shared
    machine's noise moves least), from its resource usage: a child that spins for 0.3 s of CPU
    and writes 64 MiB of fresh memory is seen to have done both; the table shows them."""
    import sys

    from bench.command_time.run import timed_usage

    spin = ("import time; t = time.process_time()\n"
            "while time.process_time() - t < 0.3: pass\n"
            "block = b'a' * (64 << 20); print(len(block))")
    seconds, stdout, usage = timed_usage([sys.executable, "-c", spin],
                                         {"PYTHONPATH": str(tmp_path)})
    assert stdout.strip() == str(64 << 20)
    assert 0.3 <= usage["cpu_s"] <= seconds + 0.05
    assert usage["faults"] >= 0.9 * (64 << 20) / 4096  # one per 4 KiB page touched
    row = scene("a", [2.0, 2.0], 1.0) | {"warm_cpu_s": 2.75, "warm_faults": 30123.0}
    assert any("| 2.75 | 30123 |" in line for line in table(record_of(row)))
