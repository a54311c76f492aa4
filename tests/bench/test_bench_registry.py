"""bench/run.py runs experiments from one registry, each behind one protocol: ``run(ctx) ->
record``, ``report(record, out)``, ``check(record, out) -> problems``; ``--only``/``--skip``
name them; adding one is its folder and a registry line."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from bench import registry  # noqa: E402
from bench.core.config import Config  # noqa: E402
from bench.core.experiment import Context  # noqa: E402


def test_every_experiment_follows_the_protocol():
    assert len(set(registry.NAMES)) == len(registry.NAMES)
    for entry in registry.EXPERIMENTS:
        for name in ("run", "report", "check"):
            assert callable(getattr(entry.experiment, name)), (entry.name, name)


def test_only_and_skip_select_by_name_and_the_paper_run_gathers_its_sections():
    assert [e.name for e in registry.select("timing,sized")] == ["timing", "sized", "paper"]
    assert [e.name for e in registry.select("setup_once")] == ["setup_once"]
    skipped = [e.name for e in registry.select(skip="sweeps,paper")]
    assert "sweeps" not in skipped and "paper" not in skipped and "timing" in skipped
    with pytest.raises(ValueError, match="unknown experiment nonsense"):
        registry.select("timing,nonsense")


def fake_experiment(calls: list):
    """An experiment of another branch's shape: the three functions, nothing else."""
    def run(ctx):
        calls.append(("run", ctx.quick, ctx.device))
        return {"value": 3}

    def report(record, out):
        calls.append(("report", "provenance" in record))
        (out / "fake.json").write_text(json.dumps(record))

    def check(record, out):
        return [] if record["value"] == 3 else ["fake: value is not 3"]

    return SimpleNamespace(run=run, report=report, check=check)


def test_an_experiment_of_three_functions_is_one_entry(tmp_path, monkeypatch):
    calls = []
    entry = registry.Entry("fake", fake_experiment(calls), "fake.json")
    monkeypatch.setattr(registry, "EXPERIMENTS", registry.EXPERIMENTS + (entry,))
    from bench import run as bench_run

    cfg = Config(bench_run.parse(["--quick"]))
    ctx = Context(out=tmp_path, quick=True, device=None, cfg=cfg)
    bench_run.run_all(registry.select("fake"), ctx)
    assert calls == [("run", True, None), ("report", True)]  # stamped before its report
    assert json.loads((tmp_path / "fake.json").read_text())["provenance"]["command"]
    assert registry.check_all([entry], tmp_path) == []
    (tmp_path / "fake.json").write_text(json.dumps({"value": 4}))
    assert registry.check_all([entry], tmp_path) == ["fake: value is not 3"]
    assert registry.check_all([entry], tmp_path / "empty", found_only=True) == [
        f"{tmp_path / 'empty'}: no experiment's results there"]


def test_the_command_line_is_small_and_names_experiments():
    text = (ROOT / "bench" / "run.py").read_text()
    assert len(text.splitlines()) <= 150
    assert "--skip-" not in text and "--only-" not in text
    done = subprocess.run([sys.executable, str(ROOT / "bench" / "run.py"), "--only", "nonsense"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == [
        "bench/run.py: unknown experiment nonsense; the experiments are "
        + ", ".join(registry.NAMES)]
