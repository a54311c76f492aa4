"""Shared test set-up: the checkout's bench package importable by any test file alone; compiled
OpenCL kernels and zpnlos-cl's records are cached inside the checkout's ignored build area; VkFFT
plans keep VkFFT's default launch parameters (measuring
them, ``tests/backends/test_fft_tuning.py``, would time every test's frame shapes once)."""

import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:  # the bench package lives in the checkout, beside tests/
    sys.path.insert(0, str(ROOT))
# a few test modules lend helpers to other folders' tests (test_cli's zpnlos and
# assert_user_error, test_direct_sums' direct sums, test_formats' file writers): importable
# whichever file runs alone
for folder in ("apps", "integration", "io"):
    if str(ROOT / "tests" / folder) not in sys.path:
        sys.path.append(str(ROOT / "tests" / folder))
os.environ.setdefault("POCL_CACHE_DIR", str(ROOT / "build" / "pocl-cache"))
Path(os.environ["POCL_CACHE_DIR"]).mkdir(parents=True, exist_ok=True)
# zpnlos-cl's own records (the VkFFT self-check's verdict) stay inside the checkout too
os.environ.setdefault("ZPNLOS_CACHE_DIR", str(ROOT / "build" / "zpnlos-cache"))
os.environ.setdefault("ZPNLOS_VKFFT_TUNING", "off")

import pytest  # noqa: E402


@pytest.fixture(scope="session")
def device():
    """The default OpenCL device (PoCL's CPU device on the test machines)."""
    from zpnlos_cl.backends.opencl.device import get_device

    return get_device()


@pytest.fixture(scope="session")
def point_32():
    """One point reflector off-centre, 0.5 m in front of a 1 m, 32 x 32 wall."""
    from zpnlos_cl import point_capture

    return point_capture([(0.1, -0.05, 0.5)], wall_points=32)


def pytest_collection_modifyitems(items):
    """The markers that follow from where a test is and what it uses: ``bench`` for every test
    of tests/bench/, ``device`` for every test that takes the ``device`` fixture."""
    for item in items:
        if "tests/bench/" in item.nodeid or item.nodeid.startswith("bench/"):
            item.add_marker(pytest.mark.bench)
        if "device" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.device)
