"""Start-up: importing the package or the command line imports only what a command needs; every
public name is still there, from the module that defines it."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
HEAVY = ("zpnlos_cl.synth.rendering", "zpnlos_cl.apps.batch.run", "zpnlos_cl.analysis.metrics",
         "zpnlos_cl.io.formats.tal", "zpnlos_cl.pipeline.reconstructor", "scipy", "h5py",
         "pyopencl", "reikna", "importlib.metadata")


def imported_after(statement: str) -> set[str]:
    """The modules a fresh interpreter holds after ``statement`` (this checkout first)."""
    code = f"import sys; {statement}; print('\\n'.join(sys.modules))"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=ROOT, env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
    assert done.returncode == 0, done.stderr
    return set(done.stdout.split())


def test_importing_the_package_or_the_command_line_imports_no_heavy_module():
    for statement in ("import zpnlos_cl", "import zpnlos_cl.apps.cli.main"):
        assert not set(HEAVY) & imported_after(statement), statement


def test_the_version_is_read_from_the_metadata_when_first_asked_for():
    import zpnlos_cl

    assert "__version__" in dir(zpnlos_cl)
    assert "importlib.metadata" in imported_after("import zpnlos_cl; zpnlos_cl.__version__")


def test_every_public_name_resolves_to_the_object_of_its_module():
    import importlib

    import zpnlos_cl

    for name in zpnlos_cl.__all__:
        value = getattr(zpnlos_cl, name)
        module = zpnlos_cl._WHERE.get(name)
        if module is not None:
            assert value is getattr(importlib.import_module(f"zpnlos_cl.{module}"), name)
    assert set(zpnlos_cl.__all__) <= set(dir(zpnlos_cl))
    try:
        zpnlos_cl.no_such_name
    except AttributeError as error:
        assert "no_such_name" in str(error)
    else:
        raise AssertionError("an unknown name resolved")


RECONSTRUCTS = """
import contextlib, io, json, sys
from zpnlos_cl.apps.cli.main import main
with contextlib.redirect_stdout(io.StringIO()) as printed:
    status = main(["reconstruct", sys.argv[1], "-o", sys.argv[2], "--json"])
print(status, json.loads(printed.getvalue())["fft"],
      *sorted(m for m in sys.modules if m == "scipy" or m.startswith("scipy.")))
"""


def test_a_plain_reconstruction_on_the_cpu_device_imports_no_scipy_package(tmp_path):
    """The default command on PoCL's CPU device takes its FFTs from scipy's pocketfft extension
    (:mod:`zpnlos_cl.host_fft`) and reads a v5 MATLAB file of numeric arrays itself: none of
    scipy's Python packages (scipy.fft's import alone costs a fresh process 0.3 s)."""
    import os

    from zpnlos_cl.apps.cli.main import main

    capture = tmp_path / "point.h5"
    assert main(["synth", "point", "-o", str(capture), "--wall-points", "16", "--quiet"]) == 0
    done = subprocess.run([sys.executable, "-c", RECONSTRUCTS, str(capture),
                           str(tmp_path / "r.h5")], capture_output=True, text=True, cwd=ROOT,
                          env=dict(os.environ, PYTHONPATH=str(ROOT)), timeout=600)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["0", "scipy"], done.stdout
