"""Every result file the benchmark writes says where it came from (``bench.core.provenance``): the
commit and whether the tree was clean, the package versions, the device, the load average before
and after, the command."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from bench.core import provenance  # noqa: E402


def git(*args):
    return subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True, text=True,
                          check=True).stdout.strip()


def test_a_result_file_records_its_commit_versions_device_load_and_command(tmp_path, monkeypatch):
    monkeypatch.setattr(sys, "argv", [str(ROOT / "bench" / "fft_check" / "run.py"), "--out", "x y"])
    began = provenance.begin(device="a test device")
    payload = provenance.write_json(tmp_path / "sub" / "r.json", {"seconds": 1.5}, began)
    record = json.loads((tmp_path / "sub" / "r.json").read_text())["provenance"]
    assert record == payload["provenance"]
    assert record["commit"] == git("rev-parse", "HEAD")
    assert record["clean"] == (git("status", "--porcelain", "--untracked-files=no") == "")
    assert record["versions"]["numpy"] == np.__version__ and record["versions"]["zpnlos_cl"]
    assert record["device"] == "a test device"
    assert record["command"] == "python bench/fft_check/run.py --out 'x y'"
    assert len(record["load_before"]) == 3 and len(record["load_after"]) == 3
    assert all(v >= 0 for v in record["load_before"] + record["load_after"])


def test_rows_are_kept_under_rows_and_the_report_line_names_the_commit(tmp_path):
    began = provenance.begin(device="d", command="python bench/asm_accuracy/run.py")
    payload = provenance.write_json(tmp_path / "rows.json", [{"a": 1}], began)
    assert payload["rows"] == [{"a": 1}]
    line = provenance.line(payload["provenance"])
    assert payload["provenance"]["commit"][:12] in line and "load average" in line
    assert "`python bench/asm_accuracy/run.py`" in line
