"""The README's Python examples run as written, one after the other (a newcomer copies them)."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def python_blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S)


def test_the_readme_has_its_examples():
    blocks = python_blocks()
    assert len(blocks) >= 2
    assert any("Reconstructor" in block for block in blocks)


def test_the_readme_examples_run(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)  # they write capture-R.h5 where they run
    namespace = {}
    for block in python_blocks():
        exec(compile(block, "README.md", "exec"), namespace)
    assert (tmp_path / "capture-R.h5").exists()
    printed = capsys.readouterr().out
    assert "RMSE against RSD" in printed
    assert namespace["recon"].volume.shape == namespace["rec"](namespace["capture"]).volume.shape
