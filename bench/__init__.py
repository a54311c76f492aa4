"""The benchmark package: the paper's Table 1, speed against accuracy, where each lens fails.

    config.py          sizes, lens sets, scenes and targets, the paper's numbers, lens keys/labels
    common.py          small shared helpers (a recorded reconstruct(), JSON cleaning, logging)
    experiments/       one module per experiment: accuracy, timing, focus, sweeps, budget, sized,
                       trimmings
    findings.py        rules that turn results into findings (verdicts, ratios, counts) as data;
                       the trimmings' rule in findings_trimmings.py
    charts.py          the PNG charts, drawn from results (data only)
    report.py          summary.md, formatted from results and findings; its timing section in
                       report_timing.py, the failure sweeps in report_sweeps.py; trimmings.md and
                       its charts in report_trimmings.py
    check.py           what ``--check`` verifies: complete and *right* (bank bytes, backends,
                       focusing, provenance) and the docs' numbers (docs_numbers.py)
    provenance.py      what every result file records of its run: commit, clean tree,
                       versions, device, load before and after, command
    docs_numbers.py    every measured number of the README and docs/ against the committed
                       result file and key it links to
    run.py             the command line (``python bench/run.py``, ``zpnlos bench``)

Importing the package sets the one bench-wide default of ``POCL_CACHE_DIR``: compiled OpenCL
kernels go to ``<checkout>/build/pocl-cache`` unless the environment says otherwise. Every script
in ``bench/`` imports this package before pyopencl.
"""

from __future__ import annotations

import os
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent

os.environ.setdefault("POCL_CACHE_DIR", str(ROOT / "build" / "pocl-cache"))
Path(os.environ["POCL_CACHE_DIR"]).mkdir(parents=True, exist_ok=True)
