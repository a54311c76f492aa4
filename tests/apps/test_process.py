"""The ``zpnlos`` process: OpenBLAS's idle threads told to sleep before numpy loads (a value the
environment gives is kept), the collector off while the command line imports and on for the
command, and an end that skips the teardown yet keeps what a normal exit keeps: the status, the
output (Python's and C's, to a pipe), the exit handlers, and a running thread's work."""

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def python(code: str, **env: str) -> subprocess.CompletedProcess:
    """``code`` in a fresh interpreter on this checkout, its output through pipes."""
    environment = {k: v for k, v in os.environ.items() if k != "OPENBLAS_THREAD_TIMEOUT"}
    environment |= {"PYTHONPATH": str(ROOT)} | env
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=ROOT, env=environment, timeout=120)


def test_openblas_threads_are_told_to_sleep_before_numpy_loads():
    done = python("import sys; from zpnlos_cl.apps.cli import process; "
                  "assert 'numpy' not in sys.modules; process.start(); import os, numpy; "
                  "print(os.environ['OPENBLAS_THREAD_TIMEOUT'])")
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["4"]


def test_a_timeout_the_environment_gives_is_kept():
    done = python("from zpnlos_cl.apps.cli import process; process.start(); import os; "
                  "print(os.environ['OPENBLAS_THREAD_TIMEOUT'])", OPENBLAS_THREAD_TIMEOUT="28")
    assert done.stdout.split() == ["28"]


def test_the_command_runs_with_the_collector_on_and_the_modules_frozen():
    done = python("import gc, sys; import zpnlos_cl.apps.cli.main as m; "
                  "m.main = lambda argv: print(gc.isenabled(), gc.get_freeze_count() > 1000) or 0; "
                  "from zpnlos_cl.apps.cli import process; process.run([])")
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["True", "True"]


def test_the_end_keeps_the_status_the_output_and_the_exit_handlers():
    done = python("import atexit, ctypes, sys; from zpnlos_cl.apps.cli import process; "
                  "atexit.register(lambda: print('handler ran')); "
                  "print('printed'); sys.stderr.write('warned'); "
                  "ctypes.CDLL(None).printf(b'from C\\n'); process.finish(3)")
    assert done.returncode == 3
    assert sorted(done.stdout.splitlines()) == ["from C", "handler ran", "printed"]
    assert done.stderr == "warned"


def test_the_end_waits_for_a_thread_still_running():
    done = python("import threading, time; from zpnlos_cl.apps.cli import process; "
                  "work = lambda: (time.sleep(0.3), print('thread done')); "
                  "threading.Thread(target=work).start(); "
                  "process.finish(0)")
    assert done.returncode == 0, done.stderr
    assert done.stdout.split("\n")[0] == "thread done"


def test_the_console_script_names_the_process_and_python_m_runs_the_command():
    text = (ROOT / "pyproject.toml").read_text()
    assert 'zpnlos = "zpnlos_cl.apps.cli.process:run"' in text
    done = subprocess.run([sys.executable, "-m", "zpnlos_cl", "--help"], capture_output=True,
                          text=True, cwd=ROOT, env=os.environ | {"PYTHONPATH": str(ROOT)})
    assert done.returncode == 0 and "reconstruct" in done.stdout
    done = subprocess.run([sys.executable, "-m", "zpnlos_cl", "info", "no-such-file.h5"],
                          capture_output=True, text=True, cwd=ROOT,
                          env=os.environ | {"PYTHONPATH": str(ROOT)})
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and "no-such-file.h5" in done.stderr
