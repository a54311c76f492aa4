"""Writing files safely: a temporary name in the target's folder renamed when complete (never a
half-written file), the user's normal file mode, JSON-ready values, file hashes.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import tempfile
from pathlib import Path

import numpy as np

from .. import interrupt, version
from ..errors import OptionError, first_line


def new_file_mode() -> int:
    """The mode a new file gets from ``open()``: 0666 without the process's umask bits."""
    mask = os.umask(0o077)  # the umask can only be read by setting it; restore it at once
    os.umask(mask)
    return 0o666 & ~mask


@contextlib.contextmanager
def atomic_path(path):
    """Yield a temporary path in ``path``'s folder; rename it to ``path`` when the block ends,
    delete it if the block fails or is interrupted (so no half file is ever left), also when
    the interruption's KeyboardInterrupt was swallowed on the way (:mod:`zpnlos_cl.interrupt`).

    The temporary file (mkstemp makes it 0600) is given the user's normal mode, 0666 & ~umask,
    before it is handed out, so the finished file has the permissions of any file a tool writes.
    """
    path = Path(path)
    if not path.parent.is_dir():
        raise OptionError(f"cannot write {path}: folder {path.parent} does not exist; create it "
                          "first")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    except OSError as error:
        raise OptionError(f"cannot write in {path.parent}: {first_line(error)}") from error
    try:
        os.fchmod(fd, new_file_mode())
    finally:
        os.close(fd)
    try:
        yield tmp
        interrupt.check()  # an interruption Python swallowed keeps the file out of place
        os.replace(tmp, path)
    except OSError as error:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise OptionError(f"cannot write {path}: {first_line(error)}") from error
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def json_ready(value):
    """A copy of ``value`` made of dict/list/str/float/int/bool/None (NaN and inf become None)."""
    if isinstance(value, dict):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_ready(v) for v in value]
    if isinstance(value, np.ndarray):
        return json_ready(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if np.isfinite(value) else None
    return value if value is None or isinstance(value, str) else str(value)


def file_sha256(path) -> str:
    """Hex SHA-256 of a file, read 1 MiB at a time."""
    digest = hashlib.sha256()
    with open(path, "rb") as stream:
        for chunk in iter(lambda: stream.read(2**20), b""):
            digest.update(chunk)
    return digest.hexdigest()


def package_version() -> str:
    """The version of zpnlos-cl that writes a file (stored in it): the installed distribution's
    (pyproject.toml's ``version``, the one place it is written)."""
    return version.package_version()
