"""The benchmark package: the paper's Table 1, speed against accuracy, where each lens fails.

    registry.py        every experiment run.py runs, one line each (--only/--skip name them)
    core/              what the experiments share: experiment (the protocol: run(ctx) -> record,
                       report(record, out), check(record, out) -> problems; the Context),
                       problems (Problems, the provenance check), config (sizes, lens sets,
                       scenes, the paper's numbers), common, provenance, docs_numbers,
                       docs_refresh
    accuracy/ trimmings/ timing/ focus/ sweeps/ budget/ sized/ defaults/ setup_once/
                       one folder per experiment: run.py (the measurement), experiment.py (the
                       protocol), check.py, report.py and findings.py where it has them
    paper/             the paper run: its sections gathered into results.json, the findings,
                       summary.md and the charts
    peers/             f-k migration in NumPy, tal in its own environment
    lens_table/ render/ batch_throughput/ fft_check/ asm_accuracy/ illumination_cost/
                       scripts run alone (``python -m bench.NAME.run``)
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
