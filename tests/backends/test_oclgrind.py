"""Every kernel of the project runs as a GPU would run it, under Oclgrind (an OpenCL device
simulator that checks every memory access and, with OCLGRIND_DATA_RACES, every data race):
tiny captures (8² walls, 4 planes, reikna's FFTs) report no error, each kernel is seen to run,
and the volume is the NumPy reference's. A planted out-of-bounds write is caught.

Each case runs ``tests/oclgrind_cases.py`` in a process of its own, with an ICD folder naming only
Oclgrind's runtime, under a timeout; the cases run side by side, one per core. Skipped where
Oclgrind is not installed (``.ci/run`` installs Debian's ``oclgrind``). Oclgrind's
uninitialised-memory check stays off: it stops on ``sincos`` with a private pointer.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from collections import Counter
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "oclgrind_cases.py"
TIMEOUT_S = 120  # a case takes 1 to 8 s of one core: the timeout catches a hang
TOLERANCE = 1e-5  # largest difference from the NumPy volume, over its largest value

# case -> kernels Oclgrind must report as launched (reikna's FFTs are "kernel_fft") and the
# reikna snippets (kernels_cl/*.mako) that must be fused into them
EXPECTED = {
    "bzp-fly": ({"kernel_fft", "plane_magnitude"},
                {"field_pad", "lens_fly", "pair_split", "spectrum_multiply"}),
    "rsd-spectral": ({"kernel_fft", "plane_magnitude"}, {"field_pad", "lens_fly", "bank_multiply"}),
    "rsd-spectral-split": ({"kernel_fft", "plane_magnitude"},
                           {"field_pad", "lens_fly", "bank_multiply"}),
    "rsd-asm": ({"kernel_fft", "asm_sum", "plane_magnitude"}, {"field_pad"}),
    "pzp2-spatial": ({"write_bank", "kernel_fft", "plane_magnitude"},
                     {"field_pad", "lens_unpack", "spectrum_multiply"}),
    "pulse-device-dft": ({"accumulate_phasor", "apply_sensor_phase", "kernel_fft",
                          "accumulate_frequency", "plane_magnitude"},
                         {"field_pad", "lens_fly", "spectrum_multiply"}),
    "confocal-pulse": ({"kernel_fft", "plane_magnitude"},
                       {"field_pad", "lens_fly", "spectrum_accumulate"}),
    "confocal-pulse-spectral": ({"kernel_fft", "plane_magnitude"},
                                {"field_pad", "lens_fly", "pair_split", "bank_sum"}),
    # scipy's FFT: the fields padded on the host as they are transformed, no snippet built
    "confocal-pulse-quadrants": ({"lens_quadrant", "quadrant_sum", "plane_magnitude"}, set()),
    "bzp-fly-quadrants": ({"lens_quadrant", "quadrant_product", "plane_magnitude"}, set()),
    "confocal-pulse-quadrants-by-four": ({"lens_quadrant", "quadrant_sum4", "plane_magnitude"},
                                         set()),
    "confocal-pulse-quadrants-by-eight": ({"lens_quadrant", "quadrant_sum8", "plane_magnitude"},
                                          set()),
    "render": ({"render_transient"}, set()),
    "lens-step": ({"lens_anchor", "lens_step"}, set()),
}


def oclgrind_runtime() -> Path | None:
    """Oclgrind's ICD runtime library: Debian's package path, or beside the ``oclgrind``
    command's installation; None where Oclgrind is not installed."""
    candidates = [Path("/usr/lib/oclgrind/liboclgrind-rt-icd.so")]
    command = shutil.which("oclgrind")
    if command:
        prefix = Path(command).resolve().parents[1]
        candidates += [prefix / "lib" / "oclgrind" / "liboclgrind-rt-icd.so",
                       prefix / "lib" / "liboclgrind-rt-icd.so"]
    return next((path for path in candidates if path.is_file()), None)


RUNTIME = oclgrind_runtime()
pytestmark = pytest.mark.skipif(RUNTIME is None, reason="Oclgrind is not installed")


@dataclass
class Report:
    """What one case under Oclgrind said: the errors it reported, the kernels it ran (name ->
    reports of their instruction counts), and the case's own result line."""

    errors: list[str]
    launches: Counter
    result: dict


# pyopencl asks, while building, for device properties that OpenCL 1.2 lacks: Oclgrind's API
# check reports each query as this error; it is the binding's, not ours
PYOPENCL_QUERY = re.compile(r"Function: clGetDeviceInfo\s+Error:\s+CL_INVALID_VALUE")


def api_errors(stderr: str) -> list[str]:
    """Oclgrind's API-check reports in ``stderr``, but for pyopencl's own property queries."""
    blocks = re.split(r"\n(?=Oclgrind - )", "\n" + stderr)
    return [block.strip() for block in blocks if block.lstrip().startswith("Oclgrind - ")
            and not PYOPENCL_QUERY.search(block)]


def run_case(case: str, tmp_path: Path, *flags: str) -> Report:
    """Run one case of ``oclgrind_cases.py`` on Oclgrind with its checks on."""
    vendors = tmp_path / "vendors"
    vendors.mkdir(exist_ok=True)
    (vendors / "oclgrind.icd").write_text(f"{RUNTIME}\n")
    log = tmp_path / f"{case}.log"
    env = dict(os.environ, OCL_ICD_VENDORS=str(vendors), PYOPENCL_CTX="oclgrind",
               OCLGRIND_DATA_RACES="1", OCLGRIND_CHECK_API="1", OCLGRIND_INST_COUNTS="1",
               OCLGRIND_LOG=str(log), OCLGRIND_MAX_ERRORS="20")
    env.pop("OCLGRIND_UNINITIALIZED", None)
    done = subprocess.run([sys.executable, str(SCRIPT), case, *flags], env=env,
                          capture_output=True, text=True, timeout=TIMEOUT_S)
    assert done.returncode == 0, f"{case} failed under Oclgrind:\n{done.stderr[-3000:]}"
    lines = [line for line in done.stdout.splitlines() if line.startswith("CASE-RESULT ")]
    assert len(lines) == 1, f"{case} printed no result:\n{done.stdout[-2000:]}"
    errors = [block.strip() for block in log.read_text().split("\n\n") if block.strip()]
    launches = Counter(re.findall(r"Instructions executed for kernel '(\w+)'", done.stdout))
    return Report(errors + api_errors(done.stderr), launches,
                  json.loads(lines[0].removeprefix("CASE-RESULT ")))


@pytest.fixture(scope="module")
def reports(tmp_path_factory) -> dict:
    """Every case's report (or the exception that stopped it), the cases run side by side."""
    folder = tmp_path_factory.mktemp("oclgrind")

    def one(case):
        try:
            return run_case(case, folder)
        except (AssertionError, subprocess.TimeoutExpired) as error:
            return error

    with ThreadPoolExecutor(max_workers=max(1, os.cpu_count() or 1)) as pool:
        return dict(zip(EXPECTED, pool.map(one, EXPECTED)))


@pytest.mark.parametrize("case", sorted(EXPECTED))
def test_every_kernel_runs_on_oclgrind_with_no_error(case, reports):
    report = reports[case]
    if isinstance(report, BaseException):
        raise report
    assert report.result["device"].startswith("Oclgrind"), report.result["device"]
    assert report.errors == []
    kernels, snippets = EXPECTED[case]
    assert kernels <= set(report.launches), f"not launched: {kernels - set(report.launches)}"
    assert snippets <= set(report.result["snippets"])
    assert report.result["peak"] > 0  # it focused: the same volume as the NumPy reference
    assert report.result["difference"] < TOLERANCE
    if case == "rsd-spectral-split":  # its bank was split to fit 1 KiB buffers
        whole = reports["rsd-spectral"]
        assert 0 < report.result["bank_bytes"] <= 1024 < whole.result["bank_bytes"]


def test_a_planted_out_of_bounds_write_is_reported(tmp_path):
    report = run_case("bzp-fly", tmp_path, "--plant-out-of-bounds")
    assert report.launches["plane_magnitude"] >= 1
    assert report.errors, "Oclgrind reported nothing for a write past the volume's end"
    assert any("Invalid write" in error and "plane_magnitude" in error for error in report.errors)
